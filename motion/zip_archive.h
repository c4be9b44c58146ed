// Uncompressed (STORED) zip archives built in memory: the .npz writer
// (npy.h) and the exporters' bundles (export/export_bundle.h) use it, and
// ZipCrc32 serves readers of zip files too. Any code may call these; pure
// functions, thread-safe, never throw.
#ifndef MUGL_MOTION_ZIP_ARCHIVE_H_
#define MUGL_MOTION_ZIP_ARCHIVE_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

// An uncompressed (STORED) zip of (file name, bytes), in order; names unique,
// non-empty, no NUL, not absolute, no ".." component; Zip64 cases refused
// (InvalidArgument).
//
// Names are zip paths: "/" separates folders ("\" is refused as a separator
// too, for the extractors that treat it as one). Non-ASCII names are flagged
// UTF-8. Every entry carries the same fixed time (1980-01-01 00:00) and mode
// (-rw-r--r--), so the same files always give the same bytes. Zip64 cases: 4
// GiB or more in any file, offset or the directory, or 65535 or more files; a
// name longer than 65535 bytes is refused too.
absl::StatusOr<std::string> SerializeStoredZip(
    const std::vector<std::pair<std::string, std::string>>& files);

// The CRC-32 that zip archives use (ISO-HDLC: reflected polynomial
// 0xEDB88320), as written by SerializeStoredZip.
uint32_t ZipCrc32(absl::string_view bytes);

// The CRC-32 of the bytes whose CRC-32 is `crc` followed by `more`:
// ZipCrc32(b, ZipCrc32(a)) == ZipCrc32(a + b), and ZipCrc32(a, 0) ==
// ZipCrc32(a). For readers that see a file in pieces.
uint32_t ZipCrc32(absl::string_view more, uint32_t crc);

}  // namespace mugl

#endif  // MUGL_MOTION_ZIP_ARCHIVE_H_
