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
// "<i4", "<i8", "|i1", "|u1", "<u2", "<u4", "<u8", "|b1" are supported, and
// numpy's unicode text "<U<n>" (n >= 1 UTF-32LE code points per element,
// itemsize 4n, shorter strings padded with NULs).
struct NpyArray {
  std::string dtype;
  std::vector<int64_t> shape;  // () is a scalar holding one element
  std::vector<char> data;      // raw little-endian elements, C order
};

// Parses a whole .npy file (format versions 1.0, 2.0 and 3.0). Refuses
// fortran_order True, big-endian and unsupported dtypes, and data whose size
// is not exactly the product of the shape times the item size.
absl::StatusOr<NpyArray> ParseNpy(absl::string_view bytes);

// What a .npy file's header declares, read from its first bytes only (the
// data need not follow): for readers of archives that decide from the header
// whether to read a member at all (motion/npz_reader.h).
struct NpyHeaderInfo {
  std::string descr;  // as written, e.g. "<f8", "|O"
  // Normalised as NpyArray::dtype, or "" if ParseNpy does not support
  // `descr` (then `unsupported` says why and data_bytes is 0).
  std::string dtype;
  std::string unsupported;
  std::vector<int64_t> shape;
  bool fortran_order = false;  // ParseNpy refuses these
  size_t header_bytes = 0;     // where the data starts
  size_t data_bytes = 0;       // product(shape) * itemsize
};

// How many bytes the header of the .npy file starting with `prefix` takes
// (magic, version, length and the dict): needs the first 10 bytes (version
// 1.0) or 12 (2.0, 3.0). InvalidArgument if they are not a .npy prefix, too
// short, or announce a header of more than 1 MiB.
absl::StatusOr<size_t> NpyHeaderSize(absl::string_view prefix);

// Parses the header of the .npy file starting with `prefix` (at least
// NpyHeaderSize bytes). InvalidArgument for a malformed header, a shape whose
// size overflows, or too few bytes; an unsupported dtype is not an error
// (NpyHeaderInfo::dtype is then empty).
absl::StatusOr<NpyHeaderInfo> ParseNpyHeaderInfo(absl::string_view prefix);

// Reads and parses the file at `path` (ReadWholeFile): NotFound if it does
// not exist, InvalidArgument if it is not a regular file.
absl::StatusOr<NpyArray> ReadNpy(const std::string& path);

// The elements converted to double / float (by static_cast; "|b1" gives 0 or
// 1). Fails if the array is malformed (data size does not match) or text
// ("<U<n>").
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

// A 0-d "<U<n>" array holding `utf8` as numpy's np.array(text) does: n is
// the number of code points (1 for the empty string, stored as one NUL).
// The empty string (never a valid file) if `utf8` is not valid UTF-8
// (overlong forms, surrogates and code points past U+10FFFF included) or
// holds a NUL.
std::string SerializeNpyUnicodeScalar(absl::string_view utf8);

// The text of a 0-d "<U<n>" array as UTF-8, trailing NULs stripped as numpy
// does. InvalidArgument if the array is not a 0-d unicode array, its data
// does not match its dtype, or it holds something other than Unicode scalar
// values.
absl::StatusOr<std::string> NpyUnicodeScalarAsUtf8(const NpyArray& array);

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
