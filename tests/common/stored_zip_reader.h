// A tiny zip reader for the tests of the zip writers (motion/zip_archive.h,
// the .npz writer, the exporters' bundles), sharing no code with them: it
// reads the central directory of a stored (uncompressed) zip and checks each
// entry's local header and CRC-32 (computed bit by bit). Test-only; pure
// functions (failures are reported through gtest).
#ifndef MUGL_TESTS_COMMON_STORED_ZIP_READER_H_
#define MUGL_TESTS_COMMON_STORED_ZIP_READER_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/string_view.h"
#include "gtest/gtest.h"

namespace mugl::testing {

inline uint32_t BitwiseCrc32(absl::string_view bytes) {
  uint32_t crc = 0xffffffffu;
  for (char c : bytes) {
    crc ^= static_cast<unsigned char>(c);
    for (int k = 0; k < 8; ++k) {
      crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
  }
  return ~crc;
}

inline uint64_t ZipLe(absl::string_view bytes, size_t pos, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; ++i) {
    v |= uint64_t{static_cast<unsigned char>(bytes.at(pos + i))} << (8 * i);
  }
  return v;
}

// Name -> contents of every entry, in the central directory's order,
// checking sizes, method (stored), local headers and CRCs; a mismatch fails
// the calling test.
inline std::vector<std::pair<std::string, std::string>> ReadStoredZip(
    absl::string_view zip) {
  std::vector<std::pair<std::string, std::string>> out;
  EXPECT_GE(zip.size(), 22u);
  const size_t eocd = zip.size() - 22;
  EXPECT_EQ(ZipLe(zip, eocd, 4), 0x06054b50u);
  const size_t count = ZipLe(zip, eocd + 10, 2);
  const size_t cd_size = ZipLe(zip, eocd + 12, 4);
  size_t cd = ZipLe(zip, eocd + 16, 4);
  EXPECT_EQ(cd + cd_size, eocd);
  for (size_t i = 0; i < count; ++i) {
    EXPECT_EQ(ZipLe(zip, cd, 4), 0x02014b50u);
    EXPECT_EQ(ZipLe(zip, cd + 10, 2), 0u);  // stored
    const uint32_t crc = ZipLe(zip, cd + 16, 4);
    const size_t size = ZipLe(zip, cd + 20, 4);
    EXPECT_EQ(ZipLe(zip, cd + 24, 4), size);
    const size_t name_len = ZipLe(zip, cd + 28, 2);
    const size_t extra_len = ZipLe(zip, cd + 30, 2);
    const size_t comment_len = ZipLe(zip, cd + 32, 2);
    const size_t local = ZipLe(zip, cd + 42, 4);
    const std::string name(zip.substr(cd + 46, name_len));
    EXPECT_EQ(ZipLe(zip, local, 4), 0x04034b50u);
    EXPECT_EQ(ZipLe(zip, local + 14, 4), crc);
    EXPECT_EQ(zip.substr(local + 30, ZipLe(zip, local + 26, 2)), name);
    const size_t data =
        local + 30 + ZipLe(zip, local + 26, 2) + ZipLe(zip, local + 28, 2);
    const std::string contents(zip.substr(data, size));
    EXPECT_EQ(BitwiseCrc32(contents), crc) << name;
    out.emplace_back(name, contents);
    cd += 46 + name_len + extra_len + comment_len;
  }
  EXPECT_EQ(cd, eocd);
  return out;
}

}  // namespace mugl::testing

#endif  // MUGL_TESTS_COMMON_STORED_ZIP_READER_H_
