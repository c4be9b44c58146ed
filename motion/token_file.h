// A bearer token read from a file: mugl-server --admin_token_file and
// mugl-client --token-file share these rules, so a file one accepts the
// other accepts too.
//
// Who may call it: the server's main and the client's commands. Stateless;
// thread-safe.
#ifndef MUGL_MOTION_TOKEN_FILE_H_
#define MUGL_MOTION_TOKEN_FILE_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

// The token in the file at `path`: its content with surrounding whitespace
// removed. INVALID_ARGUMENT if it is empty or has whitespace or control
// characters inside, or if the file is not a regular file or is over 1 MiB;
// NOT_FOUND if it cannot be read. Messages start with `what` and the path,
// e.g. `admin token file "/run/token" is empty`; none contains the token.
absl::StatusOr<std::string> ReadTokenFile(const std::string& path,
                                          absl::string_view what);

}  // namespace mugl

#endif  // MUGL_MOTION_TOKEN_FILE_H_
