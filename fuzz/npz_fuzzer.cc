// Fuzzes the .npz reader on its own (any member names and dtypes, stored or
// deflated), with and without a name filter and a small cap, and the
// conversions callers apply to what it returns.
#include <cstddef>
#include <cstdint>

#include "motion/npy.h"
#include "motion/npz_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const absl::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto arrays = mugl::ParseNpz(bytes, "fuzz");
  if (arrays.ok()) {
    for (const auto& [name, array] : *arrays) {
      (void)mugl::NpyAsDoubles(array);
      (void)mugl::NpyUnicodeScalarAsUtf8(array);
    }
  }
  mugl::NpzReadOptions options;
  options.only = {"a", "v_template"};
  options.max_total_bytes = 1 << 16;
  (void)mugl::ParseNpz(bytes, "fuzz", options);
  return 0;
}
