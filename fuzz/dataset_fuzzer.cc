// Fuzzes the HDF5 training-data reader (train/dataset.h): the bytes are a
// file handed to mugl-train or mugl-eval. They are written to a private
// temporary file (the reader takes a path, as HDF5 does) and read back;
// what is accepted must pass validation again.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "train/dataset.h"

namespace {

const std::string& ScratchPath() {
  static const std::string* path = [] {
    const char* dir = std::getenv("TMPDIR");
    return new std::string(std::string(dir != nullptr ? dir : "/tmp") +
                           "/mugl-dataset-fuzzer-" +
                           std::to_string(::getpid()) + ".h5");
  }();
  return *path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = ScratchPath();
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, file) != size) std::abort();
  std::fclose(file);
  absl::StatusOr<int64_t> peeked = mugl::PeekMotionDatasetSize(path);
  absl::StatusOr<mugl::MotionDataset> dataset = mugl::ReadMotionDataset(path);
  if (dataset.ok()) {
    if (!mugl::ValidateMotionDataset(*dataset).ok()) std::abort();
    if (!peeked.ok() || *peeked != dataset->size) std::abort();
  }
  std::remove(path.c_str());
  return 0;
}
