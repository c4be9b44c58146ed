// Bearer-token checks for the admin service: the call must carry the
// metadata "authorization: Bearer <token>" with the configured token,
// compared in constant time. No token configured: every call passes.
//
// Who may call it: the admin service (Check), main (ReadTokenFile).
// Immutable after construction; thread-safe.
#ifndef MUGL_SERVER_SECURITY_BEARER_TOKEN_H_
#define MUGL_SERVER_SECURITY_BEARER_TOKEN_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl::server {

class BearerTokenCheck {
 public:
  // An empty token disables the check.
  explicit BearerTokenCheck(std::string token) : token_(std::move(token)) {}

  bool enabled() const { return !token_.empty(); }

  // OK if disabled or `authorization` (the metadata value, absent = empty)
  // is "Bearer <token>" (scheme case-insensitive); else UNAUTHENTICATED
  // ("missing bearer token" or "invalid bearer token"), never saying how
  // close a guess came.
  absl::Status Check(absl::string_view authorization) const;

 private:
  const std::string token_;
};

// Whether a and b are equal, in time that depends only on their lengths.
bool ConstantTimeEquals(absl::string_view a, absl::string_view b);

// The token in a file: its content with surrounding whitespace removed.
// INVALID_ARGUMENT if it is empty or has whitespace or control characters
// inside, or if it is not a regular file or is over 1 MiB; NOT_FOUND if it
// cannot be read.
absl::StatusOr<std::string> ReadTokenFile(const std::string& path);

}  // namespace mugl::server

#endif  // MUGL_SERVER_SECURITY_BEARER_TOKEN_H_
