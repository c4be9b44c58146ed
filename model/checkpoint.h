// The native checkpoint: one self-describing file holding a Manifest and the
// weights, verified fully on load. Written by the importer and the trainer,
// read by the generator, the server and the info tools; any code may call
// these functions (they are thread-safe; concurrent writers to the same path
// are not supported). No exception crosses this API.
//
// File layout, all integers little-endian:
//
//   offset  size  field
//   0       8     magic "MUGLCKPT"
//   8       4     u32 format_version (= 1)
//   12      4     u32 header flags (= 0)
//   16      8     u64 manifest_len
//   24      M     manifest JSON, UTF-8 (ManifestToJson, compact)
//           8     u64 tensor_count
//                 tensor_count entries, each:
//                   u32 name_len, name bytes (UTF-8, unique, non-empty)
//                   u8 dtype (0 = float32, 1 = int64)
//                   u8 rank
//                   rank x i64 dims (each >= 0)
//                   u64 data_offset (from the start of the data section,
//                       a multiple of 64)
//                   u64 data_len (= numel * itemsize)
//                 zero padding to a 64-byte boundary of the file
//                 data section: each tensor's bytes in C order, each starting
//                   at a 64-aligned offset, no two overlapping; the writer
//                   puts them in table order with zero padding between
//   end-32  32    trailer: raw SHA-256 of every byte before it
//
// The trailer is the only checksum; its hex form is the ContentChecksum.
#ifndef MUGL_MODEL_CHECKPOINT_H_
#define MUGL_MODEL_CHECKPOINT_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "model/state_dict.h"
#include "motion/manifest.h"

namespace mugl {

// The file format this build writes and reads.
inline constexpr uint32_t kCheckpointFormatVersion = 1;

struct Checkpoint {
  Manifest manifest;
  StateDict weights;  // float32 or int64 tensors, unique non-empty names
};

// Bounds checked before anything is allocated.
struct CheckpointLimits {
  uint64_t max_file_bytes = 1ull << 30;
  uint64_t max_manifest_bytes = 16 << 20;
  uint64_t max_tensors = 4096;
  int max_rank = 8;
  uint64_t max_name_bytes = 1024;
};

// OK if `checkpoint` can be written: a valid manifest, and defined float32 or
// int64 tensors (any device or layout; they are written as contiguous CPU
// data) with unique, non-empty, UTF-8 names of at most 1024 bytes and rank at
// most 8 (the default limits, so that what is written can be read).
absl::Status ValidateCheckpoint(const Checkpoint& checkpoint);

// Validates, then replaces `path` atomically (WriteFileAtomically: a
// temporary in the same folder, flushed to disk and renamed to `path`). On
// failure `path` is untouched and the temporary file is removed; errors map
// from errno (NotFound if the folder does not exist).
absl::Status WriteCheckpoint(const std::string& path,
                             const Checkpoint& checkpoint);

// The file's bytes. Returns an empty string (which no reader accepts) if
// ValidateCheckpoint fails; call it first to learn why. Deterministic: the
// same checkpoint always gives the same bytes.
std::string SerializeCheckpoint(const Checkpoint& checkpoint);

// Reads and verifies a checkpoint file (see ParseCheckpoint). NotFound if it
// does not exist; InvalidArgument if it is not a regular file or is larger
// than limits.max_file_bytes (checked before reading); ReadWholeFile.
absl::StatusOr<Checkpoint> ReadCheckpoint(const std::string& path,
                                          const CheckpointLimits& limits = {});

// Verifies everything and returns the manifest and the tensors (contiguous
// CPU tensors owning their memory, in file order). Errors:
//   InvalidArgument     not a checkpoint (bad magic), a structure that is
//                       malformed or exceeds `limits`, an invalid manifest
//                       (the message names the field);
//   FailedPrecondition  another format version ("checkpoint format version
//                       N, this build reads 1") or header flags;
//   DataLoss            truncated, or the trailer does not match ("checksum
//                       mismatch").
// The checksum is verified before the structure is interpreted.
absl::StatusOr<Checkpoint> ParseCheckpoint(absl::string_view bytes,
                                           const CheckpointLimits& limits = {});

// What the info commands print.
struct CheckpointSummary {
  Manifest manifest;
  std::string content_sha256;   // hex of the trailer (ContentChecksum)
  std::string file_sha256;      // hex SHA-256 of the whole file
  uint64_t num_parameters = 0;  // elements over all tensors (buffers too)
  uint64_t num_tensors = 0;
};

// Verifies the file as ReadCheckpoint does, without materialising tensors.
absl::StatusOr<CheckpointSummary> InspectCheckpoint(
    const std::string& path, const CheckpointLimits& limits = {});

// Hex SHA-256 of the serialized file before its trailer: the same value as
// the trailer of SerializeCheckpoint(checkpoint), and as content_sha256 of
// the written file. Empty if ValidateCheckpoint fails.
std::string ContentChecksum(const Checkpoint& checkpoint);

}  // namespace mugl

#endif  // MUGL_MODEL_CHECKPOINT_H_
