// Fuzzes the reader of PyTorch's legacy and zip state dicts.
#include <cstddef>
#include <cstdint>

#include "model/torch_file_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  absl::StatusOr<mugl::StateDict> result = mugl::ParseTorchStateDict(
      absl::string_view(reinterpret_cast<const char*>(data), size));
  if (result.ok()) {
    for (const auto& [name, tensor] : *result) {
      // Every tensor must be real, readable memory.
      if (tensor.numel() > 0) (void)tensor.sum().item<double>();
    }
  }
  return 0;
}
