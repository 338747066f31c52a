// Bearer-token authentication shared by the server (which checks the token) and the client
// library and CLI (which send it): the token file format, the metadata entry, and the check.
// Nothing here ever puts a token into a status message.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace geodesic {

// gRPC metadata keys are lower case; the value is "Bearer <token>".
inline constexpr char kAuthorizationMetadataKey[] = "authorization";

// The token in `path`: the file's contents with surrounding whitespace (a trailing newline)
// removed. InvalidArgument when that leaves nothing or the token has inner whitespace or
// control characters (it must fit in one metadata value); the file's errors otherwise. Messages
// name the file, never its contents.
absl::StatusOr<std::string> ReadAuthTokenFile(const std::string& path);

// "Bearer <token>", the metadata value a client sends.
std::string BearerAuthorizationValue(std::string_view token);

// Compares in time that depends only on `expected`'s length, never on where the first
// difference lies, so response times reveal nothing about the token.
bool ConstantTimeEquals(std::string_view presented, std::string_view expected);

// OK when `authorization` (the metadata value, absent when the call has none) carries
// `expected_token`; Unauthenticated with a message that says what is missing otherwise.
absl::Status CheckBearerAuthorization(std::optional<std::string_view> authorization,
                                      std::string_view expected_token);

}  // namespace geodesic
