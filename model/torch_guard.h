// Turns LibTorch exceptions into absl::Status at the call site. Every function
// in model/ and train/ that calls LibTorch and returns a Status wraps the call
// in RunTorchGuarded so that no c10::Error crosses a module boundary.
// Thread-safe.
#ifndef MUGL_MODEL_TORCH_GUARD_H_
#define MUGL_MODEL_TORCH_GUARD_H_

#include <c10/util/Exception.h>

#include <exception>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace mugl {

// Runs `fn` (returning absl::Status or absl::StatusOr<T>), mapping a thrown
// c10::Error or std::exception to an Internal status that names `what`.
template <typename Fn>
auto RunTorchGuarded(const char* what, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const c10::Error& e) {
    return absl::InternalError(
        absl::StrCat(what, ": LibTorch error: ", e.what_without_backtrace()));
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat(what, ": ", e.what()));
  }
}

}  // namespace mugl

#endif  // MUGL_MODEL_TORCH_GUARD_H_
