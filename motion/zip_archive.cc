#include "motion/zip_archive.h"

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"

namespace mugl {
namespace {

absl::Status Bad(absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("zip: ", what));
}

// CRC-32 (ISO-HDLC, as zip uses: reflected polynomial 0xEDB88320).
constexpr std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}
constexpr std::array<uint32_t, 256> kCrcTable = MakeCrcTable();

void PutLe(std::string* out, uint64_t value, int num_bytes) {
  for (int i = 0; i < num_bytes; ++i) {
    out->push_back(static_cast<char>((value >> (8 * i)) & 0xff));
  }
}

// OK if `name` may name a file in the archive: non-empty, no NUL, not
// absolute, no ".." component, short enough for its 16-bit length field.
absl::Status CheckFileName(absl::string_view name) {
  const std::string shown = absl::CHexEscape(name.substr(0, 200));
  if (name.empty()) return Bad("file names must be non-empty");
  if (name.find('\0') != absl::string_view::npos) {
    return Bad(absl::StrCat("file name '", shown, "' holds a NUL"));
  }
  if (name.size() > 0xffff) {
    return Bad(absl::StrCat("file name '", shown, "...' is too long"));
  }
  if (name.front() == '/' || name.front() == '\\') {
    return Bad(absl::StrCat("file name '", shown, "' is absolute"));
  }
  for (absl::string_view part : absl::StrSplit(name, absl::ByAnyChar("/\\"))) {
    if (part == "..") {
      return Bad(
          absl::StrCat("file name '", shown, "' has a \"..\" component"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

uint32_t ZipCrc32(absl::string_view bytes) { return ZipCrc32(bytes, 0); }

uint32_t ZipCrc32(absl::string_view more, uint32_t crc) {
  uint32_t c = crc ^ 0xffffffffu;
  for (char b : more) {
    c = kCrcTable[(c ^ static_cast<unsigned char>(b)) & 0xff] ^ (c >> 8);
  }
  return c ^ 0xffffffffu;
}

absl::StatusOr<std::string> SerializeStoredZip(
    const std::vector<std::pair<std::string, std::string>>& files) {
  constexpr uint64_t kMax32 = 0xffffffffu;
  constexpr uint16_t kVersionNeeded = 20;                   // 2.0
  constexpr uint16_t kVersionMadeBy = (3 << 8) | 20;        // Unix, 2.0
  constexpr uint32_t kExternalAttributes = 0100644u << 16;  // -rw-r--r--
  constexpr uint16_t kDosDate = (0 << 9) | (1 << 5) | 1;    // 1980-01-01
  if (files.size() >= 0xffff) {
    return Bad(
        absl::StrCat(files.size(), " files need Zip64, which is unsupported"));
  }
  // Everything is checked and the directory built before the archive.
  absl::flat_hash_set<absl::string_view> seen;
  std::vector<std::string> locals;
  locals.reserve(files.size());
  std::string central;
  uint64_t offset = 0;
  for (const auto& [name, bytes] : files) {
    if (absl::Status status = CheckFileName(name); !status.ok()) {
      return status;
    }
    if (!seen.insert(name).second) {
      return Bad(
          absl::StrCat("file name '", absl::CHexEscape(name), "' is repeated"));
    }
    if (bytes.size() > kMax32 || offset > kMax32) {
      return Bad("the archive needs Zip64 (4 GiB or more), unsupported");
    }
    bool ascii = true;
    for (char c : name) ascii = ascii && static_cast<unsigned char>(c) < 0x80;
    const uint16_t flags = ascii ? 0 : 0x0800;  // bit 11: UTF-8 name

    // The fields local and central headers share, from "version needed".
    std::string common;
    PutLe(&common, kVersionNeeded, 2);
    PutLe(&common, flags, 2);
    PutLe(&common, 0, 2);  // method: stored
    PutLe(&common, 0, 2);  // time 00:00:00
    PutLe(&common, kDosDate, 2);
    PutLe(&common, ZipCrc32(bytes), 4);
    PutLe(&common, bytes.size(), 4);  // compressed size
    PutLe(&common, bytes.size(), 4);  // uncompressed size
    PutLe(&common, name.size(), 2);
    PutLe(&common, 0, 2);  // extra field length

    std::string& local = locals.emplace_back();
    PutLe(&local, 0x04034b50, 4);
    local += common;
    local += name;

    PutLe(&central, 0x02014b50, 4);
    PutLe(&central, kVersionMadeBy, 2);
    central += common;
    PutLe(&central, 0, 2);  // comment length
    PutLe(&central, 0, 2);  // disk number
    PutLe(&central, 0, 2);  // internal attributes
    PutLe(&central, kExternalAttributes, 4);
    PutLe(&central, offset, 4);
    central += name;
    offset += local.size() + bytes.size();
  }
  if (offset > kMax32 || central.size() > kMax32 ||
      offset + central.size() > kMax32) {
    return Bad("the archive needs Zip64 (4 GiB or more), unsupported");
  }
  std::string archive;
  archive.reserve(offset + central.size() + 22);
  for (size_t i = 0; i < locals.size(); ++i) {
    archive += locals[i];
    archive += files[i].second;
  }
  archive += central;
  PutLe(&archive, 0x06054b50, 4);
  PutLe(&archive, 0, 2);  // this disk
  PutLe(&archive, 0, 2);  // disk with the central directory
  PutLe(&archive, files.size(), 2);
  PutLe(&archive, files.size(), 2);
  PutLe(&archive, central.size(), 4);
  PutLe(&archive, offset, 4);
  PutLe(&archive, 0, 2);  // comment length
  return archive;
}

}  // namespace mugl
