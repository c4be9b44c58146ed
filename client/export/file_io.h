// Writing the exporters' files: a whole file at once through a temporary
// name and a rename, so a reader never sees half a file, and creating the
// output folder. Thread-safe for distinct paths.
#ifndef MUGL_CLIENT_EXPORT_FILE_IO_H_
#define MUGL_CLIENT_EXPORT_FILE_IO_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace mugl {

// Creates `dir` and its missing parents. Internal (with the reason) if it
// cannot, or if `dir` exists and is not a directory. An empty `dir` means the
// current directory and is accepted.
absl::Status EnsureDirectory(const std::string& dir);

// Writes `bytes` to "<path>.tmp" then renames it to `path`, replacing any file
// there. Internal (with the reason) on failure; the temporary is removed.
absl::Status WriteFileAtomically(const std::string& path,
                                 absl::string_view bytes);

// `dir` + "/" + `name` (just `name` if `dir` is empty; no doubled slash).
std::string JoinPath(const std::string& dir, const std::string& name);

}  // namespace mugl

#endif  // MUGL_CLIENT_EXPORT_FILE_IO_H_
