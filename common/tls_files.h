// PEM files for TLS (geodesic-server --tls-cert/--tls-key, geodesic --tls-ca), read and parsed
// up front so that a missing, unreadable or malformed file is a clear error at start-up instead
// of a failed handshake later.
#pragma once

#include <string>

#include "absl/status/statusor.h"

namespace geodesic {

struct PemKeyCertPair {
  std::string certificate_chain;  // PEM, leaf first
  std::string private_key;        // PEM
};

// Reads the server's certificate chain and private key and checks that both parse and that the
// key belongs to the certificate. Errors name the file and the problem, never key material.
absl::StatusOr<PemKeyCertPair> ReadPemKeyCertPair(const std::string& cert_file,
                                                  const std::string& key_file);

// Reads one or more PEM certificates (the roots a client trusts) and checks that they parse.
absl::StatusOr<std::string> ReadPemCertificates(const std::string& file);

}  // namespace geodesic
