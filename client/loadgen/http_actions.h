// The class names of a server's model over HTTP (GET /v1/actions), for
// mugl-loadgen --protocol http: random classes and --class names.
//
// Who may call it: mugl_loadgen_main.cc. Blocking; thread-safe.
#ifndef MUGL_CLIENT_LOADGEN_HTTP_ACTIONS_H_
#define MUGL_CLIENT_LOADGEN_HTTP_ACTIONS_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace mugl::loadgen {

// The class names of `model`'s default version (of the server's default
// model when `model` is empty), in class id order; Unavailable if `target`
// (host:port) cannot be reached within `timeout`, or the status its error
// object names (NotFound for a model the server does not serve).
absl::StatusOr<std::vector<std::string>> FetchActionNamesOverHttp(
    const std::string& target, const std::string& model,
    absl::Duration timeout);

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_HTTP_ACTIONS_H_
