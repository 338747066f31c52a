#include "common/tls_files.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <memory>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/file_bytes.h"

namespace geodesic {
namespace {

struct BioDeleter {
  void operator()(BIO* bio) const { BIO_free(bio); }
};
struct X509Deleter {
  void operator()(X509* x509) const { X509_free(x509); }
};
struct KeyDeleter {
  void operator()(EVP_PKEY* key) const { EVP_PKEY_free(key); }
};

std::unique_ptr<BIO, BioDeleter> MemoryBio(const std::string& bytes) {
  return std::unique_ptr<BIO, BioDeleter>(
      BIO_new_mem_buf(bytes.data(), static_cast<int>(bytes.size())));
}

absl::StatusOr<std::string> ReadTlsFile(const std::string& what, const std::string& path) {
  if (path.empty()) return absl::InvalidArgumentError(absl::StrCat(what, " file name is empty"));
  absl::StatusOr<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) {
    return absl::Status(bytes.status().code(), absl::StrCat(what, ": ", bytes.status().message()));
  }
  return bytes;
}

// The certificates in `pem`, in order; empty when none parses.
std::vector<std::unique_ptr<X509, X509Deleter>> ParseCertificates(const std::string& pem) {
  std::vector<std::unique_ptr<X509, X509Deleter>> certificates;
  std::unique_ptr<BIO, BioDeleter> bio = MemoryBio(pem);
  while (X509* certificate = PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr)) {
    certificates.emplace_back(certificate);
  }
  ERR_clear_error();  // the end of the input is reported as an error
  return certificates;
}

}  // namespace

absl::StatusOr<PemKeyCertPair> ReadPemKeyCertPair(const std::string& cert_file,
                                                  const std::string& key_file) {
  PemKeyCertPair pair;
  absl::StatusOr<std::string> certificate = ReadTlsFile("TLS certificate", cert_file);
  if (!certificate.ok()) return certificate.status();
  absl::StatusOr<std::string> key = ReadTlsFile("TLS private key", key_file);
  if (!key.ok()) return key.status();
  std::vector<std::unique_ptr<X509, X509Deleter>> chain = ParseCertificates(*certificate);
  if (chain.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("TLS certificate ", cert_file, " holds no PEM certificate"));
  }
  std::unique_ptr<BIO, BioDeleter> key_bio = MemoryBio(*key);
  std::unique_ptr<EVP_PKEY, KeyDeleter> private_key(
      PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr));
  ERR_clear_error();
  if (private_key == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        "TLS private key ", key_file, " holds no PEM private key (or it is passphrase-protected)"));
  }
  if (X509_check_private_key(chain.front().get(), private_key.get()) != 1) {
    ERR_clear_error();
    return absl::InvalidArgumentError(absl::StrCat(
        "TLS private key ", key_file, " does not belong to the certificate in ", cert_file));
  }
  pair.certificate_chain = *std::move(certificate);
  pair.private_key = *std::move(key);
  return pair;
}

absl::StatusOr<std::string> ReadPemCertificates(const std::string& file) {
  absl::StatusOr<std::string> pem = ReadTlsFile("TLS CA certificate", file);
  if (!pem.ok()) return pem.status();
  if (ParseCertificates(*pem).empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("TLS CA certificate ", file, " holds no PEM certificate"));
  }
  return pem;
}

}  // namespace geodesic
