// Reading and writing numpy's .npy files, and writing .npz archives of them
// (uncompressed zip, as numpy.savez writes; motion/zip_archive.h). Input is
// treated as hostile: every size is checked before use. Any code may call
// these; they are thread-safe (no shared state) and never throw. Little-endian
// hosts only.
#ifndef MUGL_MOTION_NPY_H_
#define MUGL_MOTION_NPY_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "motion/zip_archive.h"  // the archive format; ZipCrc32 for readers

namespace mugl {

// One array. `dtype` is numpy's type string, normalised to "<" for
// multi-byte types and "|" for single-byte ones: "<f2", "<f4", "<f8", "<i2",
// "<i4", "<i8", "|i1", "|u1", "<u2", "<u4", "<u8", "|b1" are supported.
struct NpyArray {
  std::string dtype;
  std::vector<int64_t> shape;  // () is a scalar holding one element
  std::vector<char> data;      // raw little-endian elements, C order
};

// Parses a whole .npy file (format versions 1.0, 2.0 and 3.0). Refuses
// fortran_order True, big-endian and unsupported dtypes, and data whose size
// is not exactly the product of the shape times the item size.
absl::StatusOr<NpyArray> ParseNpy(absl::string_view bytes);

// Reads and parses the file at `path` (ReadWholeFile): NotFound if it does
// not exist, InvalidArgument if it is not a regular file.
absl::StatusOr<NpyArray> ReadNpy(const std::string& path);

// The elements converted to double / float (by static_cast; "|b1" gives 0 or
// 1). Fails only if the array is malformed (data size does not match).
absl::StatusOr<std::vector<double>> NpyAsDoubles(const NpyArray& array);
absl::StatusOr<std::vector<float>> NpyAsFloats(const NpyArray& array);

// A .npy file (version 1.0 unless the header needs more than 64 KiB, then
// 2.0) whose data starts at a multiple of 64 bytes, as numpy writes it.
// `dtype` is one of the supported type strings ("=" or "<" and "|" are all
// accepted), and `num_bytes` must be the product of `shape` times the item
// size; if they are not, the result is the empty string (never a valid file)
// and WriteNpy() reports why.
std::string SerializeNpy(absl::string_view dtype,
                         const std::vector<int64_t>& shape, const void* data,
                         size_t num_bytes);

// SerializeNpy("<f4", shape, data, product(shape) * 4).
std::string SerializeNpyFloat(const std::vector<int64_t>& shape,
                              const float* data);

// Writes SerializeNpy(...) to `path` atomically (WriteFileAtomically).
// InvalidArgument for a bad dtype, shape or size; Internal if the file cannot
// be written.
absl::Status WriteNpy(const std::string& path, absl::string_view dtype,
                      const std::vector<int64_t>& shape, const void* data,
                      size_t num_bytes);

// An uncompressed (STORED) zip archive holding, for each (name, bytes) pair,
// the file "<name>.npy", in the given order (SerializeStoredZip); numpy.load
// reads it as a dict name -> array. Each `bytes` must be a valid .npy file
// (e.g. from SerializeNpy); names must be unique, non-empty and without NUL,
// and "<name>.npy" a valid zip file name (not absolute, no ".." component).
// Archives needing Zip64 (any size or offset of 4 GiB or more, or 65535+
// entries) are refused. All failures are InvalidArgument.
absl::StatusOr<std::string> SerializeNpz(
    const std::vector<std::pair<std::string, std::string>>& named_npy_bytes);

// Writes SerializeNpz(...) to `path` atomically (WriteFileAtomically): its
// errors, or Internal if the file cannot be written.
absl::Status WriteNpz(
    const std::string& path,
    const std::vector<std::pair<std::string, std::string>>& named_npy_bytes);

}  // namespace mugl

#endif  // MUGL_MOTION_NPY_H_
