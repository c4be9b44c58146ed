// Fuzzes the native checkpoint reader. The trailer checksum would stop almost
// every mutation at the first check, so half the inputs get their trailer
// recomputed: the structural checks behind it are fuzzed too.
#include <cstddef>
#include <cstdint>
#include <string>

#include "model/checkpoint.h"
#include "motion/sha256.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  if (size > 33 && (data[size - 1] & 1)) {
    mugl::Sha256Hasher hasher;
    hasher.Update(absl::string_view(bytes).substr(0, size - 32));
    const auto digest = hasher.FinishRaw();
    bytes.replace(size - 32, 32, reinterpret_cast<const char*>(digest.data()),
                  32);
  }
  mugl::CheckpointLimits limits;
  limits.max_file_bytes = 8 << 20;
  absl::StatusOr<mugl::Checkpoint> checkpoint =
      mugl::ParseCheckpoint(bytes, limits);
  if (checkpoint.ok()) {
    // What was accepted must serialise again.
    (void)mugl::SerializeCheckpoint(*checkpoint);
  }
  return 0;
}
