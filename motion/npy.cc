#include "motion/npy.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "motion/file_io.h"
#include "motion/zip_archive.h"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "motion/npy.cc assumes a little-endian host"
#endif

namespace mugl {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;
constexpr size_t kMaxHeaderBytes = size_t{1} << 20;
constexpr size_t kMaxDims = 64;
constexpr size_t kAlign = 64;

absl::Status Bad(absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("npy: ", what));
}

// A supported element type.
struct Dtype {
  char kind = 0;  // 'f', 'i', 'u' or 'b'
  size_t itemsize = 0;
  std::string Name() const {
    return absl::StrCat(itemsize == 1 ? "|" : "<", std::string(1, kind),
                        itemsize);
  }
};

absl::StatusOr<Dtype> ParseDtype(absl::string_view s) {
  const std::string shown = absl::StrCat("dtype '", absl::CHexEscape(s), "'");
  if (s.size() < 3 || s.size() > 4) {
    return Bad(absl::StrCat(shown, " is not supported"));
  }
  Dtype d;
  d.kind = s[1];
  const absl::string_view digits = s.substr(2);
  if (digits == "1") {
    d.itemsize = 1;
  } else if (digits == "2") {
    d.itemsize = 2;
  } else if (digits == "4") {
    d.itemsize = 4;
  } else if (digits == "8") {
    d.itemsize = 8;
  } else {
    return Bad(absl::StrCat(shown, " is not supported"));
  }
  const char order = s[0];
  if (order == '>' && d.itemsize > 1) {
    return Bad(absl::StrCat(shown, " is big-endian, which is unsupported"));
  }
  if (order != '<' && order != '=' && order != '|' && order != '>') {
    return Bad(absl::StrCat(shown, " has no byte order"));
  }
  if (order == '|' && d.itemsize > 1) {
    return Bad(absl::StrCat(shown, " has no byte order"));
  }
  const bool ok = (d.kind == 'f' && d.itemsize >= 2) || d.kind == 'i' ||
                  d.kind == 'u' || (d.kind == 'b' && d.itemsize == 1);
  if (!ok) return Bad(absl::StrCat(shown, " is not supported"));
  return d;
}

// Number of bytes of an array of `shape`, or an error on negative dims or
// overflow.
absl::StatusOr<size_t> DataBytes(const std::vector<int64_t>& shape,
                                 size_t itemsize) {
  if (shape.size() > kMaxDims) {
    return Bad(absl::StrCat("more than ", kMaxDims, " dimensions"));
  }
  uint64_t total = itemsize;
  for (int64_t dim : shape) {
    if (dim < 0) return Bad(absl::StrCat("negative dimension ", dim));
    if (__builtin_mul_overflow(total, static_cast<uint64_t>(dim), &total) ||
        total > std::numeric_limits<size_t>::max()) {
      return Bad("array size overflows");
    }
  }
  return static_cast<size_t>(total);
}

// A parser for the header, a Python dict literal such as
// {'descr': '<f8', 'fortran_order': False, 'shape': (24, 3), }
class HeaderParser {
 public:
  explicit HeaderParser(absl::string_view text) : text_(text) {}

  absl::Status Parse(std::string* descr, std::vector<int64_t>* shape) {
    bool have_descr = false, have_order = false, have_shape = false;
    SkipSpace();
    if (!Eat('{')) return Error("does not start with '{'");
    while (true) {
      SkipSpace();
      if (Eat('}')) break;
      std::string key;
      if (absl::Status s = ParseString(&key); !s.ok()) return s;
      SkipSpace();
      if (!Eat(':')) return Error("expected ':'");
      SkipSpace();
      if (key == "descr" && !have_descr) {
        have_descr = true;
        if (absl::Status s = ParseString(descr); !s.ok()) return s;
      } else if (key == "fortran_order" && !have_order) {
        have_order = true;
        if (Eat("True")) {
          return Bad("fortran_order True is unsupported");
        } else if (!Eat("False")) {
          return Error("fortran_order is not True or False");
        }
      } else if (key == "shape" && !have_shape) {
        have_shape = true;
        if (absl::Status s = ParseShape(shape); !s.ok()) return s;
      } else {
        return Error(absl::StrCat("unexpected or repeated key '",
                                  absl::CHexEscape(key), "'"));
      }
      SkipSpace();
      if (Eat('}')) break;
      if (!Eat(',')) return Error("expected ',' or '}'");
    }
    SkipSpace();
    if (pos_ != text_.size()) return Error("text after the closing '}'");
    if (!have_descr || !have_order || !have_shape) {
      return Error("needs the keys 'descr', 'fortran_order' and 'shape'");
    }
    return absl::OkStatus();
  }

 private:
  absl::Status Error(absl::string_view what) const {
    return Bad(absl::StrCat("bad header at character ", pos_, ": ", what));
  }
  void SkipSpace() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n' ||
            text_[pos_] == '\r')) {
      ++pos_;
    }
  }
  bool Eat(char c) {
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool Eat(absl::string_view word) {
    if (text_.substr(pos_, word.size()) == word) {
      pos_ += word.size();
      return true;
    }
    return false;
  }
  // 'text' or "text", without escapes.
  absl::Status ParseString(std::string* out) {
    if (pos_ >= text_.size() || (text_[pos_] != '\'' && text_[pos_] != '"')) {
      return Error("expected a string");
    }
    const char quote = text_[pos_++];
    const size_t end = text_.find(quote, pos_);
    if (end == absl::string_view::npos) return Error("unterminated string");
    const absl::string_view body = text_.substr(pos_, end - pos_);
    if (body.find('\\') != absl::string_view::npos) {
      return Error("escapes in strings are unsupported");
    }
    *out = std::string(body);
    pos_ = end + 1;
    return absl::OkStatus();
  }
  // A tuple of non-negative decimal integers: (), (5,), (3, 4) or (3, 4,).
  absl::Status ParseShape(std::vector<int64_t>* shape) {
    shape->clear();
    if (!Eat('(')) return Error("shape is not a tuple");
    bool trailing_comma = false;
    while (true) {
      SkipSpace();
      if (Eat(')')) break;
      if (pos_ >= text_.size() || !absl::ascii_isdigit(text_[pos_])) {
        return Error("shape holds something other than an integer");
      }
      int64_t value = 0;
      while (pos_ < text_.size() && absl::ascii_isdigit(text_[pos_])) {
        if (__builtin_mul_overflow(value, 10, &value) ||
            __builtin_add_overflow(value, text_[pos_] - '0', &value)) {
          return Error("dimension overflows");
        }
        ++pos_;
      }
      if (shape->size() >= kMaxDims) {
        return Error(absl::StrCat("more than ", kMaxDims, " dimensions"));
      }
      shape->push_back(value);
      SkipSpace();
      trailing_comma = Eat(',');
      if (!trailing_comma) {
        SkipSpace();
        if (!Eat(')')) return Error("expected ',' or ')' in the shape");
        break;
      }
    }
    if (shape->size() == 1 && !trailing_comma) {
      return Error("shape (n) is not a tuple; numpy writes (n,)");
    }
    return absl::OkStatus();
  }

  absl::string_view text_;
  size_t pos_ = 0;
};

struct ParsedHeader {
  Dtype dtype;
  std::vector<int64_t> shape;
  size_t data_offset = 0;
  size_t data_bytes = 0;
};

// Checks everything about a .npy file without copying its data.
absl::StatusOr<ParsedHeader> ParseHeader(absl::string_view bytes) {
  if (bytes.size() < kMagicSize + 2 ||
      bytes.substr(0, kMagicSize) != absl::string_view(kMagic, kMagicSize)) {
    return Bad("not a .npy file (no \\x93NUMPY magic)");
  }
  const int major = static_cast<unsigned char>(bytes[6]);
  const int minor = static_cast<unsigned char>(bytes[7]);
  if (minor != 0 || major < 1 || major > 3) {
    return Bad(
        absl::StrCat("format version ", major, ".", minor, " is unsupported"));
  }
  const size_t len_bytes = major == 1 ? 2 : 4;
  if (bytes.size() < kMagicSize + 2 + len_bytes) return Bad("truncated header");
  size_t header_len = 0;
  for (size_t i = 0; i < len_bytes; ++i) {
    header_len |= size_t{static_cast<unsigned char>(bytes[8 + i])} << (8 * i);
  }
  const size_t header_start = kMagicSize + 2 + len_bytes;
  if (header_len > kMaxHeaderBytes) {
    return Bad(absl::StrCat("header of ", header_len, " bytes is too long"));
  }
  if (bytes.size() - header_start < header_len) return Bad("truncated header");
  const absl::string_view text = bytes.substr(header_start, header_len);
  for (char c : text) {
    // Versions 1 and 2 are latin-1, 3 is UTF-8; this parser needs only ASCII.
    if (static_cast<unsigned char>(c) >= 0x80 || c == '\0') {
      return Bad("header has non-ASCII or NUL characters");
    }
  }
  ParsedHeader parsed;
  std::string descr;
  HeaderParser parser(text);
  if (absl::Status s = parser.Parse(&descr, &parsed.shape); !s.ok()) return s;
  absl::StatusOr<Dtype> dtype = ParseDtype(descr);
  if (!dtype.ok()) return dtype.status();
  parsed.dtype = *dtype;
  absl::StatusOr<size_t> data_bytes =
      DataBytes(parsed.shape, parsed.dtype.itemsize);
  if (!data_bytes.ok()) return data_bytes.status();
  parsed.data_offset = header_start + header_len;
  parsed.data_bytes = *data_bytes;
  const size_t have = bytes.size() - parsed.data_offset;
  if (have != parsed.data_bytes) {
    return Bad(absl::StrCat("shape (", absl::StrJoin(parsed.shape, ", "),
                            ") of ", descr, " needs ", parsed.data_bytes,
                            " data bytes, the file has ", have));
  }
  return parsed;
}

template <typename T>
T Load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

double HalfToDouble(uint16_t h) {
  const int sign = h >> 15;
  const int exponent = (h >> 10) & 0x1f;
  const int mantissa = h & 0x3ff;
  double v;
  if (exponent == 0) {
    v = std::ldexp(mantissa, -24);
  } else if (exponent == 31) {
    v = mantissa == 0 ? std::numeric_limits<double>::infinity()
                      : std::numeric_limits<double>::quiet_NaN();
  } else {
    v = std::ldexp(mantissa | 0x400, exponent - 25);
  }
  return sign ? -v : v;
}

// Converts every element to Out.
template <typename Out>
absl::StatusOr<std::vector<Out>> Convert(const NpyArray& array) {
  absl::StatusOr<Dtype> dtype = ParseDtype(array.dtype);
  if (!dtype.ok()) return dtype.status();
  absl::StatusOr<size_t> num_bytes = DataBytes(array.shape, dtype->itemsize);
  if (!num_bytes.ok()) return num_bytes.status();
  if (*num_bytes != array.data.size()) {
    return Bad(absl::StrCat("array holds ", array.data.size(),
                            " bytes, its shape needs ", *num_bytes));
  }
  const size_t n = *num_bytes / dtype->itemsize;
  std::vector<Out> out(n);
  const char* p = array.data.data();
  const size_t w = dtype->itemsize;
  for (size_t i = 0; i < n; ++i, p += w) {
    switch (dtype->kind) {
      case 'f':
        out[i] = w == 2   ? static_cast<Out>(HalfToDouble(Load<uint16_t>(p)))
                 : w == 4 ? static_cast<Out>(Load<float>(p))
                          : static_cast<Out>(Load<double>(p));
        break;
      case 'i':
        out[i] = w == 1   ? static_cast<Out>(Load<int8_t>(p))
                 : w == 2 ? static_cast<Out>(Load<int16_t>(p))
                 : w == 4 ? static_cast<Out>(Load<int32_t>(p))
                          : static_cast<Out>(Load<int64_t>(p));
        break;
      case 'u':
        out[i] = w == 1   ? static_cast<Out>(Load<uint8_t>(p))
                 : w == 2 ? static_cast<Out>(Load<uint16_t>(p))
                 : w == 4 ? static_cast<Out>(Load<uint32_t>(p))
                          : static_cast<Out>(Load<uint64_t>(p));
        break;
      default:  // 'b'
        out[i] = *p != 0 ? Out{1} : Out{0};
        break;
    }
  }
  return out;
}

absl::StatusOr<std::string> SerializeChecked(absl::string_view dtype_name,
                                             const std::vector<int64_t>& shape,
                                             const void* data,
                                             size_t num_bytes) {
  absl::StatusOr<Dtype> dtype = ParseDtype(dtype_name);
  if (!dtype.ok()) return dtype.status();
  absl::StatusOr<size_t> expected = DataBytes(shape, dtype->itemsize);
  if (!expected.ok()) return expected.status();
  if (*expected != num_bytes) {
    return Bad(absl::StrCat("shape (", absl::StrJoin(shape, ", "), ") of ",
                            dtype->Name(), " needs ", *expected,
                            " bytes, given ", num_bytes));
  }
  if (num_bytes > 0 && data == nullptr) return Bad("data is null");
  std::string shape_text = absl::StrJoin(shape, ", ");
  if (shape.size() == 1) shape_text += ",";
  std::string header =
      absl::StrCat("{'descr': '", dtype->Name(),
                   "', 'fortran_order': False, 'shape': (", shape_text, "), }");
  // Version 1.0 has a 2-byte header length; numpy moves to 2.0 beyond it.
  size_t prefix = kMagicSize + 2 + 2;
  if (prefix + header.size() + 1 + kAlign > 0xffff) prefix = kMagicSize + 2 + 4;
  const size_t unpadded = prefix + header.size() + 1;  // + '\n'
  header.append((kAlign - unpadded % kAlign) % kAlign, ' ');
  header.push_back('\n');

  std::string out(kMagic, kMagicSize);
  out.push_back(prefix == 10 ? '\x01' : '\x02');
  out.push_back('\0');
  const size_t len = header.size();
  for (size_t i = 0; i < prefix - kMagicSize - 2; ++i) {
    out.push_back(static_cast<char>((len >> (8 * i)) & 0xff));
  }
  out += header;
  if (num_bytes > 0) out.append(static_cast<const char*>(data), num_bytes);
  return out;
}

// Internal with `status`'s message, as WriteNpy and WriteNpz promise for
// files that cannot be written.
absl::Status AsWriteError(const absl::Status& status) {
  if (status.ok()) return status;
  return absl::InternalError(status.message());
}

}  // namespace

absl::StatusOr<NpyArray> ParseNpy(absl::string_view bytes) {
  absl::StatusOr<ParsedHeader> parsed = ParseHeader(bytes);
  if (!parsed.ok()) return parsed.status();
  NpyArray array;
  array.dtype = parsed->dtype.Name();
  array.shape = std::move(parsed->shape);
  const absl::string_view data = bytes.substr(parsed->data_offset);
  array.data.assign(data.begin(), data.end());
  return array;
}

absl::StatusOr<NpyArray> ReadNpy(const std::string& path) {
  absl::StatusOr<std::string> bytes = ReadWholeFile(path, kNoFileSizeLimit);
  if (!bytes.ok()) return bytes.status();
  absl::StatusOr<NpyArray> array = ParseNpy(*bytes);
  if (!array.ok()) {
    return absl::Status(array.status().code(),
                        absl::StrCat(path, ": ", array.status().message()));
  }
  return array;
}

absl::StatusOr<std::vector<double>> NpyAsDoubles(const NpyArray& array) {
  return Convert<double>(array);
}

absl::StatusOr<std::vector<float>> NpyAsFloats(const NpyArray& array) {
  return Convert<float>(array);
}

std::string SerializeNpy(absl::string_view dtype,
                         const std::vector<int64_t>& shape, const void* data,
                         size_t num_bytes) {
  absl::StatusOr<std::string> out =
      SerializeChecked(dtype, shape, data, num_bytes);
  return out.ok() ? *std::move(out) : std::string();
}

std::string SerializeNpyFloat(const std::vector<int64_t>& shape,
                              const float* data) {
  absl::StatusOr<size_t> num_bytes = DataBytes(shape, sizeof(float));
  if (!num_bytes.ok()) return std::string();
  return SerializeNpy("<f4", shape, data, *num_bytes);
}

absl::Status WriteNpy(const std::string& path, absl::string_view dtype,
                      const std::vector<int64_t>& shape, const void* data,
                      size_t num_bytes) {
  absl::StatusOr<std::string> bytes =
      SerializeChecked(dtype, shape, data, num_bytes);
  if (!bytes.ok()) return bytes.status();
  return AsWriteError(WriteFileAtomically(path, *bytes));
}

absl::StatusOr<std::string> SerializeNpz(
    const std::vector<std::pair<std::string, std::string>>& named_npy_bytes) {
  if (named_npy_bytes.size() >= 0xffff) {
    return Bad(absl::StrCat("npz: ", named_npy_bytes.size(),
                            " arrays need Zip64, which is unsupported"));
  }
  std::vector<std::pair<std::string, std::string>> files;
  files.reserve(named_npy_bytes.size());
  for (const auto& [name, bytes] : named_npy_bytes) {
    if (name.empty() || name.find('\0') != std::string::npos) {
      return Bad("npz: array names must be non-empty and without NUL");
    }
    if (absl::StatusOr<ParsedHeader> h = ParseHeader(bytes); !h.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("npz: array '", name,
                       "' is not a valid .npy: ", h.status().message()));
    }
    files.emplace_back(name + ".npy", bytes);
  }
  return SerializeStoredZip(files);
}

absl::Status WriteNpz(
    const std::string& path,
    const std::vector<std::pair<std::string, std::string>>& named_npy_bytes) {
  absl::StatusOr<std::string> archive = SerializeNpz(named_npy_bytes);
  if (!archive.ok()) return archive.status();
  return AsWriteError(WriteFileAtomically(path, *archive));
}

}  // namespace mugl
