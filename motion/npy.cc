#include "motion/npy.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "motion/file_io.h"
#include "motion/status_macros.h"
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

// The most code points of a "<U<n>" element (itemsize 4n); far beyond any
// text the project reads or writes.
constexpr size_t kMaxUnicodeChars = size_t{1} << 24;

// A supported element type.
struct Dtype {
  char kind = 0;  // 'f', 'i', 'u', 'b' or 'U' (UTF-32LE text)
  size_t itemsize = 0;
  std::string Name() const {
    if (kind == 'U') return absl::StrCat("<U", itemsize / 4);
    return absl::StrCat(itemsize == 1 ? "|" : "<", std::string(1, kind),
                        itemsize);
  }
};

// "<U<n>" / "=U<n>" (n >= 1 code points of UTF-32LE).
absl::StatusOr<Dtype> ParseUnicodeDtype(absl::string_view s,
                                        const std::string& shown) {
  if (s[0] == '>') {
    return Bad(absl::StrCat(shown, " is big-endian, which is unsupported"));
  }
  if (s[0] != '<' && s[0] != '=') {
    return Bad(absl::StrCat(shown, " has no byte order"));
  }
  const absl::string_view digits = s.substr(2);
  if (digits.empty() || digits.size() > 9 || digits[0] == '0') {
    return Bad(absl::StrCat(shown, " is not supported"));
  }
  size_t chars = 0;
  for (char c : digits) {
    if (!absl::ascii_isdigit(c)) {
      return Bad(absl::StrCat(shown, " is not supported"));
    }
    chars = chars * 10 + static_cast<size_t>(c - '0');
  }
  if (chars > kMaxUnicodeChars) {
    return Bad(absl::StrCat(shown, " is longer than ", kMaxUnicodeChars,
                            " characters"));
  }
  Dtype d;
  d.kind = 'U';
  d.itemsize = chars * 4;
  return d;
}

absl::StatusOr<Dtype> ParseDtype(absl::string_view s) {
  const std::string shown = absl::StrCat("dtype '", absl::CHexEscape(s), "'");
  if (s.size() >= 3 && s[1] == 'U') return ParseUnicodeDtype(s, shown);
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

  // `fortran_order` receives the flag; Parse itself accepts either value.
  absl::Status Parse(std::string* descr, std::vector<int64_t>* shape,
                     bool* fortran_order) {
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
          *fortran_order = true;
        } else if (Eat("False")) {
          *fortran_order = false;
        } else {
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

// The magic, version and header length: where the header text starts and
// how long it is. Needs only the first 12 bytes.
struct HeaderPrefix {
  size_t text_start = 0;
  size_t text_bytes = 0;
};

absl::StatusOr<HeaderPrefix> ParsePrefix(absl::string_view bytes) {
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
  HeaderPrefix prefix;
  for (size_t i = 0; i < len_bytes; ++i) {
    prefix.text_bytes |= size_t{static_cast<unsigned char>(bytes[8 + i])}
                         << (8 * i);
  }
  prefix.text_start = kMagicSize + 2 + len_bytes;
  if (prefix.text_bytes > kMaxHeaderBytes) {
    return Bad(
        absl::StrCat("header of ", prefix.text_bytes, " bytes is too long"));
  }
  return prefix;
}

// The header's dict: its descr (unparsed), shape and order.
absl::Status ParseHeaderText(absl::string_view bytes,
                             const HeaderPrefix& prefix, std::string* descr,
                             std::vector<int64_t>* shape, bool* fortran_order) {
  if (bytes.size() - prefix.text_start < prefix.text_bytes) {
    return Bad("truncated header");
  }
  const absl::string_view text =
      bytes.substr(prefix.text_start, prefix.text_bytes);
  for (char c : text) {
    // Versions 1 and 2 are latin-1, 3 is UTF-8; this parser needs only ASCII.
    if (static_cast<unsigned char>(c) >= 0x80 || c == '\0') {
      return Bad("header has non-ASCII or NUL characters");
    }
  }
  HeaderParser parser(text);
  return parser.Parse(descr, shape, fortran_order);
}

// Checks everything about a .npy file without copying its data.
absl::StatusOr<ParsedHeader> ParseHeader(absl::string_view bytes) {
  MUGL_ASSIGN_OR_RETURN(const HeaderPrefix prefix, ParsePrefix(bytes));
  ParsedHeader parsed;
  std::string descr;
  bool fortran_order = false;
  MUGL_RETURN_IF_ERROR(
      ParseHeaderText(bytes, prefix, &descr, &parsed.shape, &fortran_order));
  if (fortran_order) return Bad("fortran_order True is unsupported");
  MUGL_ASSIGN_OR_RETURN(parsed.dtype, ParseDtype(descr));
  MUGL_ASSIGN_OR_RETURN(parsed.data_bytes,
                        DataBytes(parsed.shape, parsed.dtype.itemsize));
  parsed.data_offset = prefix.text_start + prefix.text_bytes;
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
  if (dtype->kind == 'U') {
    return Bad(
        absl::StrCat("dtype '", dtype->Name(), "' is text, not numbers"));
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

absl::StatusOr<size_t> NpyHeaderSize(absl::string_view prefix) {
  MUGL_ASSIGN_OR_RETURN(const HeaderPrefix parsed, ParsePrefix(prefix));
  return parsed.text_start + parsed.text_bytes;
}

absl::StatusOr<NpyHeaderInfo> ParseNpyHeaderInfo(absl::string_view prefix) {
  MUGL_ASSIGN_OR_RETURN(const HeaderPrefix parsed, ParsePrefix(prefix));
  NpyHeaderInfo info;
  MUGL_RETURN_IF_ERROR(ParseHeaderText(prefix, parsed, &info.descr, &info.shape,
                                       &info.fortran_order));
  info.header_bytes = parsed.text_start + parsed.text_bytes;
  absl::StatusOr<Dtype> dtype = ParseDtype(info.descr);
  if (!dtype.ok()) {
    info.unsupported = std::string(dtype.status().message());
    // The shape must still be sane.
    MUGL_RETURN_IF_ERROR(DataBytes(info.shape, 1).status());
    return info;
  }
  info.dtype = dtype->Name();
  MUGL_ASSIGN_OR_RETURN(info.data_bytes,
                        DataBytes(info.shape, dtype->itemsize));
  return info;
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

std::string SerializeNpyUnicodeScalar(absl::string_view utf8) {
  std::vector<char32_t> chars;
  size_t i = 0;
  while (i < utf8.size()) {
    const unsigned char b0 = static_cast<unsigned char>(utf8[i]);
    size_t len;
    char32_t c;
    if (b0 < 0x80) {
      len = 1;
      c = b0;
    } else if (b0 >= 0xc2 && b0 < 0xe0) {
      len = 2;
      c = b0 & 0x1f;
    } else if (b0 >= 0xe0 && b0 < 0xf0) {
      len = 3;
      c = b0 & 0x0f;
    } else if (b0 >= 0xf0 && b0 < 0xf5) {
      len = 4;
      c = b0 & 0x07;
    } else {
      return std::string();  // continuation byte, overlong lead, or > U+10FFFF
    }
    if (utf8.size() - i < len) return std::string();
    for (size_t k = 1; k < len; ++k) {
      const unsigned char b = static_cast<unsigned char>(utf8[i + k]);
      if ((b & 0xc0) != 0x80) return std::string();
      c = (c << 6) | (b & 0x3f);
    }
    const char32_t least[] = {0, 0, 0x80, 0x800, 0x10000};
    if (c < least[len] || c > 0x10ffff || (c >= 0xd800 && c <= 0xdfff) ||
        c == 0) {
      return std::string();
    }
    chars.push_back(c);
    i += len;
  }
  if (chars.size() > kMaxUnicodeChars) return std::string();
  if (chars.empty()) chars.push_back(0);  // np.array('') is '<U1'
  std::string data(chars.size() * 4, '\0');
  for (size_t k = 0; k < chars.size(); ++k) {
    for (int b = 0; b < 4; ++b) {
      data[k * 4 + b] = static_cast<char>((chars[k] >> (8 * b)) & 0xff);
    }
  }
  return SerializeNpy(absl::StrCat("<U", chars.size()), {}, data.data(),
                      data.size());
}

absl::StatusOr<std::string> NpyUnicodeScalarAsUtf8(const NpyArray& array) {
  MUGL_ASSIGN_OR_RETURN(const Dtype dtype, ParseDtype(array.dtype));
  if (dtype.kind != 'U' || !array.shape.empty()) {
    return Bad(absl::StrCat("expected a 0-d unicode array, not shape (",
                            absl::StrJoin(array.shape, ", "), ") of ",
                            array.dtype));
  }
  if (array.data.size() != dtype.itemsize) {
    return Bad(absl::StrCat("unicode scalar holds ", array.data.size(),
                            " bytes, its dtype needs ", dtype.itemsize));
  }
  size_t n = dtype.itemsize / 4;
  auto code_point = [&](size_t k) {
    char32_t c = 0;
    for (int b = 0; b < 4; ++b) {
      c |= char32_t{static_cast<unsigned char>(array.data[k * 4 + b])}
           << (8 * b);
    }
    return c;
  };
  while (n > 0 && code_point(n - 1) == 0) --n;
  std::string out;
  for (size_t k = 0; k < n; ++k) {
    const char32_t c = code_point(k);
    if (c > 0x10ffff || (c >= 0xd800 && c <= 0xdfff)) {
      return Bad(absl::StrCat("unicode scalar holds ", static_cast<uint32_t>(c),
                              ", not a Unicode scalar value"));
    }
    if (c < 0x80) {
      out.push_back(static_cast<char>(c));
    } else if (c < 0x800) {
      out.push_back(static_cast<char>(0xc0 | (c >> 6)));
      out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
    } else if (c < 0x10000) {
      out.push_back(static_cast<char>(0xe0 | (c >> 12)));
      out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3f)));
      out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
    } else {
      out.push_back(static_cast<char>(0xf0 | (c >> 18)));
      out.push_back(static_cast<char>(0x80 | ((c >> 12) & 0x3f)));
      out.push_back(static_cast<char>(0x80 | ((c >> 6) & 0x3f)));
      out.push_back(static_cast<char>(0x80 | (c & 0x3f)));
    }
  }
  return out;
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
