// Fuzzes manifest JSON parsing and validation.
#include <cstddef>
#include <cstdint>

#include "motion/manifest.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  absl::StatusOr<mugl::Manifest> manifest = mugl::ParseManifestJson(
      absl::string_view(reinterpret_cast<const char*>(data), size));
  if (manifest.ok()) (void)mugl::ManifestToJson(*manifest).dump();
  return 0;
}
