#include "motion/npz_reader.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <utility>

#include "absl/container/flat_hash_set.h"
#include "absl/status/status.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "motion/file_io.h"
#include "motion/status_macros.h"
#include "motion/zip_archive.h"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "motion/npz_reader.cc assumes a little-endian host"
#endif

namespace mugl {
namespace {

constexpr size_t kEndRecordBytes = 22;
constexpr size_t kCentralRecordBytes = 46;
constexpr size_t kLocalHeaderBytes = 30;
constexpr uint16_t kStored = 0;
constexpr uint16_t kDeflated = 8;
// Deflate cannot expand data by more than 1032:1 (a 258-byte match in about
// two bits); a member claiming more is lying about its size.
constexpr uint64_t kMaxDeflateRatio = 1032;

// A member of the archive as its central directory describes it.
struct Member {
  absl::string_view file_name;  // "<name>.npy"
  uint16_t method = 0;
  uint32_t crc = 0;
  uint64_t uncompressed_bytes = 0;
  absl::string_view data;  // the stored or deflated bytes
};

uint64_t Le(absl::string_view bytes, size_t pos, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; ++i) {
    v |= uint64_t{static_cast<unsigned char>(bytes[pos + i])} << (8 * i);
  }
  return v;
}

std::string Shown(absl::string_view name) {
  return absl::CHexEscape(name.substr(0, 200));
}

// The central directory, every record's local header and data bounds-checked.
absl::StatusOr<std::vector<Member>> ReadDirectory(absl::string_view bytes) {
  auto bad = [](absl::string_view what) {
    return absl::InvalidArgumentError(what);
  };
  if (bytes.size() < kEndRecordBytes) return bad("too short for a zip archive");
  // The end record, followed by its comment of at most 64 KiB.
  size_t end = absl::string_view::npos;
  const size_t lowest =
      bytes.size() - kEndRecordBytes -
      std::min<size_t>(bytes.size() - kEndRecordBytes, 0xffff);
  for (size_t p = bytes.size() - kEndRecordBytes + 1; p-- > lowest;) {
    if (Le(bytes, p, 4) == 0x06054b50 &&
        p + kEndRecordBytes + Le(bytes, p + 20, 2) == bytes.size()) {
      end = p;
      break;
    }
  }
  if (end == absl::string_view::npos) {
    return bad("no zip end-of-central-directory record (truncated?)");
  }
  const uint64_t count = Le(bytes, end + 10, 2);
  const uint64_t dir_size = Le(bytes, end + 12, 4);
  const uint64_t dir_offset = Le(bytes, end + 16, 4);
  if (Le(bytes, end + 4, 2) != 0 || Le(bytes, end + 6, 2) != 0 ||
      Le(bytes, end + 8, 2) != count) {
    return bad("multi-disk zip archives are unsupported");
  }
  if (count == 0xffff || dir_size == 0xffffffff || dir_offset == 0xffffffff) {
    return bad("Zip64 archives (4 GiB or more) are unsupported");
  }
  if (dir_offset > end || dir_size > end - dir_offset) {
    return bad("zip central directory is out of bounds");
  }
  std::vector<Member> members;
  members.reserve(count);
  size_t p = dir_offset;
  const size_t dir_end = dir_offset + dir_size;
  for (uint64_t i = 0; i < count; ++i) {
    if (dir_end - p < kCentralRecordBytes || Le(bytes, p, 4) != 0x02014b50) {
      return bad("zip central directory is truncated or corrupt");
    }
    const uint64_t flags = Le(bytes, p + 8, 2);
    const uint64_t method = Le(bytes, p + 10, 2);
    const uint64_t crc = Le(bytes, p + 16, 4);
    const uint64_t compressed = Le(bytes, p + 20, 4);
    const uint64_t uncompressed = Le(bytes, p + 24, 4);
    const uint64_t name_len = Le(bytes, p + 28, 2);
    const uint64_t extra_len = Le(bytes, p + 30, 2);
    const uint64_t comment_len = Le(bytes, p + 32, 2);
    const uint64_t local = Le(bytes, p + 42, 4);
    if (dir_end - p - kCentralRecordBytes <
        name_len + extra_len + comment_len) {
      return bad("zip central directory is truncated");
    }
    Member member;
    member.file_name = bytes.substr(p + kCentralRecordBytes, name_len);
    const std::string shown = Shown(member.file_name);
    if (flags & 1) {
      return bad(absl::StrCat("member '", shown, "' is encrypted"));
    }
    if (compressed == 0xffffffff || uncompressed == 0xffffffff ||
        local == 0xffffffff) {
      return bad(absl::StrCat("member '", shown,
                              "' needs Zip64 (4 GiB or more), unsupported"));
    }
    if (method != kStored && method != kDeflated) {
      return bad(absl::StrCat("member '", shown, "' uses compression method ",
                              method,
                              "; only stored and deflated are "
                              "supported"));
    }
    if (method == kStored && compressed != uncompressed) {
      return bad(absl::StrCat("member '", shown, "' is stored with ",
                              compressed, " bytes but says it holds ",
                              uncompressed));
    }
    // The local header (its sizes may be Zip64 placeholders, as numpy.savez
    // writes them, or zero with a data descriptor: the central directory's
    // are used), its own name, extra field, then the data; all before the
    // central directory.
    if (local > dir_offset || dir_offset - local < kLocalHeaderBytes ||
        Le(bytes, local, 4) != 0x04034b50) {
      return bad(absl::StrCat("member '", shown, "' has no local header"));
    }
    const uint64_t local_name_len = Le(bytes, local + 26, 2);
    const uint64_t data_start =
        local + kLocalHeaderBytes + local_name_len + Le(bytes, local + 28, 2);
    if (data_start > dir_offset || compressed > dir_offset - data_start) {
      return bad(absl::StrCat("member '", shown, "' is out of bounds"));
    }
    if (bytes.substr(local + kLocalHeaderBytes, local_name_len) !=
        member.file_name) {
      return bad(absl::StrCat("member '", shown,
                              "' has another name in its local header"));
    }
    member.method = static_cast<uint16_t>(method);
    member.crc = static_cast<uint32_t>(crc);
    member.uncompressed_bytes = uncompressed;
    member.data = bytes.substr(data_start, compressed);
    members.push_back(member);
    p += kCentralRecordBytes + name_len + extra_len + comment_len;
  }
  return members;
}

// A member's bytes in order, from a stored copy or raw deflate, never more
// than asked for.
class MemberReader {
 public:
  explicit MemberReader(const Member& member) : member_(member) {}
  MemberReader(const MemberReader&) = delete;
  MemberReader& operator=(const MemberReader&) = delete;
  ~MemberReader() {
    if (started_) inflateEnd(&stream_);
  }

  // Exactly `n` more bytes into `out`.
  absl::Status Read(char* out, size_t n) {
    if (member_.method == kStored) {
      if (member_.data.size() - stored_pos_ < n) {
        return absl::InvalidArgumentError("stored data is too short");
      }
      if (n > 0) std::memcpy(out, member_.data.data() + stored_pos_, n);
      stored_pos_ += n;
      return absl::OkStatus();
    }
    MUGL_RETURN_IF_ERROR(Start());
    while (n > 0) {
      const size_t chunk = std::min<size_t>(n, size_t{1} << 30);
      stream_.next_out = reinterpret_cast<Bytef*>(out);
      stream_.avail_out = static_cast<uInt>(chunk);
      while (stream_.avail_out > 0) {
        if (ended_) {
          return absl::InvalidArgumentError(
              absl::StrCat("inflates to fewer bytes than the stated ",
                           member_.uncompressed_bytes));
        }
        MUGL_RETURN_IF_ERROR(Step());
      }
      out += chunk;
      n -= chunk;
    }
    return absl::OkStatus();
  }

  // After the stated size: the data must end here.
  absl::Status Finish() {
    if (member_.method == kStored) return absl::OkStatus();
    MUGL_RETURN_IF_ERROR(Start());
    char extra;
    stream_.next_out = reinterpret_cast<Bytef*>(&extra);
    stream_.avail_out = 1;
    while (!ended_) {
      MUGL_RETURN_IF_ERROR(Step());
      if (stream_.avail_out == 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("inflates to more than the stated ",
                         member_.uncompressed_bytes, " bytes"));
      }
    }
    return absl::OkStatus();
  }

 private:
  absl::Status Start() {
    if (started_) return absl::OkStatus();
    std::memset(&stream_, 0, sizeof(stream_));
    if (inflateInit2(&stream_, -MAX_WBITS) != Z_OK) {
      return absl::ResourceExhaustedError("zlib could not start inflating");
    }
    started_ = true;
    // Directory sizes are below 4 GiB (no Zip64), so they fit a uInt.
    stream_.next_in =
        reinterpret_cast<Bytef*>(const_cast<char*>(member_.data.data()));
    stream_.avail_in = static_cast<uInt>(member_.data.size());
    return absl::OkStatus();
  }

  // One call of inflate into the current output window.
  absl::Status Step() {
    const int ret = inflate(&stream_, Z_NO_FLUSH);
    if (ret == Z_STREAM_END) {
      ended_ = true;
      return absl::OkStatus();
    }
    if (ret == Z_OK) return absl::OkStatus();  // progress was made
    if (ret == Z_BUF_ERROR && stream_.avail_in == 0) {
      return absl::InvalidArgumentError("deflate data is truncated");
    }
    return absl::InvalidArgumentError(absl::StrCat(
        "deflate data is corrupt (zlib: ",
        stream_.msg != nullptr ? stream_.msg : "error ", ret, ")"));
  }

  const Member& member_;
  size_t stored_pos_ = 0;
  z_stream stream_;
  bool started_ = false;
  bool ended_ = false;
};

// Transposes `array`'s data from Fortran (column-major) order to C order.
void FortranToC(size_t itemsize, NpyArray* array) {
  const std::vector<int64_t>& shape = array->shape;
  const size_t n = itemsize == 0 ? 0 : array->data.size() / itemsize;
  if (shape.size() < 2 || n == 0) return;
  std::vector<size_t> stride(shape.size());  // Fortran strides, in elements
  size_t s = 1;
  for (size_t d = 0; d < shape.size(); ++d) {
    stride[d] = s;
    s *= static_cast<size_t>(shape[d]);
  }
  std::vector<char> out(array->data.size());
  std::vector<int64_t> index(shape.size(), 0);
  for (size_t c = 0; c < n; ++c) {
    size_t f = 0;
    for (size_t d = 0; d < shape.size(); ++d) {
      f += static_cast<size_t>(index[d]) * stride[d];
    }
    std::memcpy(out.data() + c * itemsize, array->data.data() + f * itemsize,
                itemsize);
    for (size_t d = shape.size(); d-- > 0;) {
      if (++index[d] < shape[d]) break;
      index[d] = 0;
    }
  }
  array->data = std::move(out);
}

}  // namespace

absl::StatusOr<absl::flat_hash_map<std::string, NpyArray>> ParseNpz(
    absl::string_view bytes, absl::string_view source,
    const NpzReadOptions& options) {
  auto fail = [&](absl::StatusCode code, absl::string_view what) {
    return absl::Status(code, absl::StrCat(source, ": npz: ", what));
  };
  absl::StatusOr<std::vector<Member>> members = ReadDirectory(bytes);
  if (!members.ok()) {
    return fail(members.status().code(), members.status().message());
  }
  const absl::flat_hash_set<std::string> only(options.only.begin(),
                                              options.only.end());
  absl::flat_hash_set<absl::string_view> seen;
  absl::flat_hash_map<std::string, NpyArray> arrays;
  int64_t total_bytes = 0;
  for (const Member& member : *members) {
    const std::string shown = Shown(member.file_name);
    if (!seen.insert(member.file_name).second) {
      return fail(absl::StatusCode::kInvalidArgument,
                  absl::StrCat("member '", shown, "' is repeated"));
    }
    // Not an array (numpy.load would hand it out as bytes).
    if (!absl::EndsWith(member.file_name, ".npy")) continue;
    const std::string name(
        member.file_name.substr(0, member.file_name.size() - 4));
    const bool named = only.contains(name);
    if (!only.empty() && !named) continue;
    auto member_error = [&](absl::StatusCode code, absl::string_view what) {
      return fail(code, absl::StrCat("member '", shown, "': ", what));
    };
    if (member.method == kDeflated &&
        member.uncompressed_bytes >
            member.data.size() * kMaxDeflateRatio + 1024) {
      return member_error(
          absl::StatusCode::kInvalidArgument,
          absl::StrCat("claims ", member.uncompressed_bytes, " bytes from ",
                       member.data.size(),
                       " deflated ones, more than deflate can give"));
    }

    // The .npy header first: its fixed prefix, then the dict.
    MemberReader reader(member);
    std::string header(std::min<uint64_t>(member.uncompressed_bytes, 12), '\0');
    absl::Status read = reader.Read(header.data(), header.size());
    absl::StatusOr<size_t> header_size =
        read.ok() ? NpyHeaderSize(header) : read;
    if (header_size.ok() && *header_size > member.uncompressed_bytes) {
      header_size = absl::InvalidArgumentError(
          absl::StrCat("its .npy header of ", *header_size,
                       " bytes is longer than the member"));
    }
    if (!header_size.ok()) {
      return member_error(absl::StatusCode::kInvalidArgument,
                          header_size.status().message());
    }
    const size_t have = header.size();
    if (*header_size > have) {
      header.resize(*header_size);
      read = reader.Read(header.data() + have, *header_size - have);
      if (!read.ok()) {
        return member_error(absl::StatusCode::kInvalidArgument, read.message());
      }
    }
    absl::StatusOr<NpyHeaderInfo> info =
        ParseNpyHeaderInfo(absl::string_view(header).substr(0, *header_size));
    if (!info.ok()) {
      return member_error(absl::StatusCode::kInvalidArgument,
                          info.status().message());
    }
    if (info->dtype.empty()) {
      if (!named) continue;  // object arrays and the like, not asked for
      return member_error(absl::StatusCode::kInvalidArgument,
                          info->unsupported);
    }
    if (info->header_bytes + info->data_bytes != member.uncompressed_bytes) {
      return member_error(
          absl::StatusCode::kInvalidArgument,
          absl::StrCat("shape (", absl::StrJoin(info->shape, ", "), ") of ",
                       info->dtype, " needs ", info->data_bytes,
                       " data bytes after its ", info->header_bytes,
                       "-byte header; the zip directory says the member is ",
                       member.uncompressed_bytes, " bytes"));
    }
    const uint64_t data_bytes = info->data_bytes;
    if (data_bytes > static_cast<uint64_t>(std::max<int64_t>(
                         0, options.max_total_bytes - total_bytes))) {
      return member_error(
          absl::StatusCode::kResourceExhausted,
          absl::StrCat("its ", data_bytes, " bytes would bring the arrays to ",
                       total_bytes + static_cast<int64_t>(data_bytes),
                       " bytes, more than the limit of ",
                       options.max_total_bytes));
    }
    total_bytes += static_cast<int64_t>(data_bytes);

    NpyArray array;
    array.dtype = info->dtype;
    array.shape = info->shape;
    array.data.resize(data_bytes);
    // A header shorter than the 12 bytes first read leaves data in `header`.
    const size_t early = header.size() - *header_size;
    if (early > 0)
      std::memcpy(array.data.data(), header.data() + *header_size, early);
    read = reader.Read(array.data.data() + early, data_bytes - early);
    if (read.ok()) read = reader.Finish();
    if (!read.ok()) {
      return member_error(absl::StatusCode::kInvalidArgument, read.message());
    }
    const uint32_t crc =
        ZipCrc32(absl::string_view(array.data.data(), array.data.size()),
                 ZipCrc32(absl::string_view(header).substr(0, *header_size)));
    if (crc != member.crc) {
      return member_error(absl::StatusCode::kInvalidArgument,
                          "fails its CRC-32 check");
    }
    if (info->fortran_order) {
      const size_t elements = [&] {
        size_t e = 1;
        for (int64_t d : array.shape) e *= static_cast<size_t>(d);
        return e;
      }();
      FortranToC(elements == 0 ? 0 : data_bytes / elements, &array);
    }
    arrays.emplace(name, std::move(array));
  }
  return arrays;
}

absl::StatusOr<absl::flat_hash_map<std::string, NpyArray>> ReadNpz(
    const std::string& path, const NpzReadOptions& options) {
  MUGL_ASSIGN_OR_RETURN(const std::string bytes,
                        ReadWholeFile(path, kNoFileSizeLimit));
  return ParseNpz(bytes, path, options);
}

}  // namespace mugl
