#include "common/auth_token.h"

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/file_bytes.h"

namespace geodesic {

absl::StatusOr<std::string> ReadAuthTokenFile(const std::string& path) {
  absl::StatusOr<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) {
    return absl::Status(bytes.status().code(),
                        absl::StrCat("auth token file: ", bytes.status().message()));
  }
  const std::string token(absl::StripAsciiWhitespace(*bytes));
  if (token.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("auth token file ", path, " is empty (it must hold the token)"));
  }
  for (char c : token) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x21 || u > 0x7e) {
      return absl::InvalidArgumentError(
          absl::StrCat("auth token file ", path,
                       " holds whitespace or non-printable characters inside the token (a token "
                       "is one line of printable ASCII)"));
    }
  }
  return token;
}

std::string BearerAuthorizationValue(std::string_view token) {
  return std::string("Bearer ").append(token);
}

bool ConstantTimeEquals(std::string_view presented, std::string_view expected) {
  // Every byte of `expected` is visited whatever `presented` holds; a length difference is
  // folded into the same accumulator instead of returning early.
  unsigned char difference = presented.size() == expected.size() ? 0 : 1;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const unsigned char p = i < presented.size() ? static_cast<unsigned char>(presented[i]) : 0;
    difference |= p ^ static_cast<unsigned char>(expected[i]);
  }
  return difference == 0;
}

absl::Status CheckBearerAuthorization(std::optional<std::string_view> authorization,
                                      std::string_view expected_token) {
  if (!authorization.has_value()) {
    return absl::UnauthenticatedError(
        "this server requires a bearer token: send metadata 'authorization: Bearer <token>' "
        "(geodesic --auth-token-file FILE)");
  }
  constexpr std::string_view kScheme = "Bearer ";
  if (authorization->size() < kScheme.size() ||
      !absl::EqualsIgnoreCase(absl::string_view(authorization->data(), kScheme.size()),
                              absl::string_view(kScheme.data(), kScheme.size()))) {
    return absl::UnauthenticatedError(
        "the authorization metadata is not of the form 'Bearer <token>'");
  }
  if (!ConstantTimeEquals(authorization->substr(kScheme.size()), expected_token)) {
    return absl::UnauthenticatedError("the bearer token is not valid for this server");
  }
  return absl::OkStatus();
}

}  // namespace geodesic
