// Reading numpy .npz archives (numpy.savez and numpy.savez_compressed: a zip
// of "<name>.npy" members, stored or deflated) into named NpyArrays, for the
// SMPL-X body-model reader and the SMPL-X motion-file converter. Input is
// treated as hostile: every offset and size is bounds-checked, deflated
// members are inflated with zlib only up to the size their .npy header and
// the zip directory promise (and a caller's cap), and members whose dtype is
// unsupported (object arrays, strings the caller does not ask for) are
// skipped unless asked for by name. Members whose name does not end in ".npy"
// are not arrays and are skipped; Fortran-ordered members are transposed, so
// every NpyArray is in C order. Local headers may carry numpy.savez's Zip64
// placeholders (force_zip64: sizes 0xffffffff, the real ones in the central
// directory); archives that really need Zip64 (4 GiB) are refused. Any code
// may call these; thread-safe (no shared state), never throws. Little-endian
// hosts only.
#ifndef MUGL_MOTION_NPZ_READER_H_
#define MUGL_MOTION_NPZ_READER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "motion/npy.h"

namespace mugl {

struct NpzReadOptions {
  // Only these members (names without ".npy") are parsed; empty: all members
  // whose dtype ParseNpy supports. A listed name that is missing is NOT an
  // error here (callers name the missing key themselves).
  std::vector<std::string> only;
  // The most bytes the parsed arrays may hold together; ResourceExhausted
  // beyond it (before inflating).
  int64_t max_total_bytes = int64_t{4} << 30;
};

// The archive's arrays by name (without ".npy"). InvalidArgument (naming the
// member) for a malformed zip, a member that is not a valid .npy, a deflated
// member that inflates to other than its stated size, or a CRC mismatch;
// ResourceExhausted past options.max_total_bytes. `source` names the archive
// in messages (e.g. its path).
absl::StatusOr<absl::flat_hash_map<std::string, NpyArray>> ParseNpz(
    absl::string_view bytes, absl::string_view source,
    const NpzReadOptions& options = {});

// Reads the file at `path` (ReadWholeFile: NotFound if missing,
// InvalidArgument if not a regular file) and parses it with ParseNpz.
absl::StatusOr<absl::flat_hash_map<std::string, NpyArray>> ReadNpz(
    const std::string& path, const NpzReadOptions& options = {});

}  // namespace mugl

#endif  // MUGL_MOTION_NPZ_READER_H_
