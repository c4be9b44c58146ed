// Fuzzes the .npy parser and the conversions callers apply to its result.
#include <cstddef>
#include <cstdint>

#include "motion/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  absl::StatusOr<mugl::NpyArray> array = mugl::ParseNpy(
      absl::string_view(reinterpret_cast<const char*>(data), size));
  if (array.ok()) {
    (void)mugl::NpyAsFloats(*array);
    (void)mugl::NpyAsDoubles(*array);
  }
  return 0;
}
