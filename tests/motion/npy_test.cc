#include "motion/npy.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/common/stored_zip_reader.h"

namespace mugl {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using std::string_literals::operator""s;

std::string SharedFile(const std::string& name) {
  return std::string(MUGL_SHARED_DIR) + "/" + name;
}

bool Exists(const std::string& path) { return std::ifstream(path).good(); }

std::string ReadAll(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(file),
                     std::istreambuf_iterator<char>());
}

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/npy_test_" + name;
}

TEST(NpyTest, ReadsSkeleton) {
  const std::string path = SharedFile("skeleton.npy");
  if (!Exists(path)) GTEST_SKIP() << path << " is absent; skipping";
  absl::StatusOr<NpyArray> array = ReadNpy(path);
  ASSERT_TRUE(array.ok()) << array.status();
  EXPECT_EQ(array->dtype, "<f8");
  EXPECT_THAT(array->shape, ElementsAre(24, 3));
  absl::StatusOr<std::vector<double>> values = NpyAsDoubles(*array);
  ASSERT_TRUE(values.ok()) << values.status();
  ASSERT_EQ(values->size(), 72u);
  double sum = 0;
  for (double v : *values) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_LT(std::abs(v), 10.0);  // metres
    sum += std::abs(v);
  }
  EXPECT_GT(sum, 0.0);
  absl::StatusOr<std::vector<float>> floats = NpyAsFloats(*array);
  ASSERT_TRUE(floats.ok());
  for (size_t i = 0; i < values->size(); ++i) {
    EXPECT_FLOAT_EQ((*floats)[i], static_cast<float>((*values)[i]));
  }
}

TEST(NpyTest, ReadsViewpoint) {
  const std::string path = SharedFile("viewpoint.npy");
  if (!Exists(path)) GTEST_SKIP() << path << " is absent; skipping";
  absl::StatusOr<NpyArray> array = ReadNpy(path);
  ASSERT_TRUE(array.ok()) << array.status();
  EXPECT_EQ(array->dtype, "<f8");
  EXPECT_THAT(array->shape, ElementsAre(3, 32, 288));
  EXPECT_EQ(array->data.size(), 3u * 32 * 288 * 8);
  // The data follows numpy's 128-byte header.
  EXPECT_EQ(std::string(array->data.begin(), array->data.end()),
            ReadAll(path).substr(128));
}

template <typename T>
void ExpectRoundTrip(const std::string& dtype,
                     const std::vector<int64_t>& shape,
                     const std::vector<T>& values) {
  SCOPED_TRACE(dtype);
  const std::string bytes =
      SerializeNpy(dtype, shape, values.data(), values.size() * sizeof(T));
  ASSERT_FALSE(bytes.empty());
  // Data starts at a multiple of 64, after a newline-terminated header.
  const size_t header_len = static_cast<unsigned char>(bytes[8]) |
                            static_cast<unsigned char>(bytes[9]) << 8;
  EXPECT_EQ((10 + header_len) % 64, 0u);
  EXPECT_EQ(bytes[9 + header_len], '\n');
  EXPECT_EQ(bytes.size(), 10 + header_len + values.size() * sizeof(T));
  absl::StatusOr<NpyArray> array = ParseNpy(bytes);
  ASSERT_TRUE(array.ok()) << array.status();
  EXPECT_EQ(array->shape, shape);
  ASSERT_EQ(array->data.size(), values.size() * sizeof(T));
  if (!values.empty()) {
    EXPECT_EQ(
        std::memcmp(array->data.data(), values.data(), array->data.size()), 0);
  }
  absl::StatusOr<std::vector<double>> doubles = NpyAsDoubles(*array);
  ASSERT_TRUE(doubles.ok()) << doubles.status();
  ASSERT_EQ(doubles->size(), values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ((*doubles)[i], static_cast<double>(values[i]));
  }
}

TEST(NpyTest, RoundTrips) {
  ExpectRoundTrip<float>("<f4", {2, 3}, {1, -2, 3.5f, 4, 5, 6e-20f});
  ExpectRoundTrip<double>("<f8", {4}, {1e300, -0.0, 3, 4});
  ExpectRoundTrip<int64_t>("<i8", {2, 1, 2}, {INT64_MIN / 2, -1, 0, 7});
  ExpectRoundTrip<int32_t>("<i4", {}, {-123});
  ExpectRoundTrip<uint8_t>("|u1", {5}, {0, 1, 2, 254, 255});
  ExpectRoundTrip<int8_t>("|i1", {2}, {-128, 127});
  ExpectRoundTrip<uint16_t>("<u2", {1}, {65535});
  ExpectRoundTrip<float>("<f4", {0, 3}, {});
  // "=" is accepted and written as "<".
  absl::StatusOr<NpyArray> a =
      ParseNpy(SerializeNpy("=f4", {1}, "\0\0\x80?", 4));
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->dtype, "<f4");
  EXPECT_THAT(*NpyAsFloats(*a), ElementsAre(1.0f));
}

TEST(NpyTest, HeaderMatchesNumpy) {
  const std::vector<float> v(7, 0.0f);
  struct Case {
    std::string bytes;
    std::string header;
  };
  const Case cases[] = {
      {SerializeNpyFloat({2, 3}, v.data()),
       "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"},
      {SerializeNpyFloat({7}, v.data()),
       "{'descr': '<f4', 'fortran_order': False, 'shape': (7,), }"},
      {SerializeNpy("|b1", {}, "\x01", 1),
       "{'descr': '|b1', 'fortran_order': False, 'shape': (), }"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(c.bytes.substr(0, 8), "\x93NUMPY\x01\x00"s);
    EXPECT_EQ(c.bytes.substr(10, c.header.size()), c.header);
    // Then spaces up to the newline before the data.
    const size_t newline = c.bytes.find('\n');
    EXPECT_EQ(newline % 64, 63u);
    EXPECT_EQ(
        c.bytes.substr(10 + c.header.size(), newline - 10 - c.header.size()),
        std::string(newline - 10 - c.header.size(), ' '));
  }
}

TEST(NpyTest, ParsesVersionsTwoAndThreeAndHalf) {
  for (char version : {'\x02', '\x03'}) {
    const std::string header =
        "{\"descr\":\"<f2\",\"shape\":(2,),\"fortran_order\":False}\n";
    std::string bytes = "\x93NUMPY"s + version + "\0"s;
    const uint32_t len = header.size();
    bytes.append(reinterpret_cast<const char*>(&len), 4);
    bytes += header;
    bytes += "\x00\x3c\x00\xc0"s;  // 1.0 and -2.0 in half precision
    absl::StatusOr<NpyArray> array = ParseNpy(bytes);
    ASSERT_TRUE(array.ok()) << array.status();
    EXPECT_EQ(array->dtype, "<f2");
    EXPECT_THAT(*NpyAsDoubles(*array), ElementsAre(1.0, -2.0));
  }
}

// A version 1.0 file with the given header text and data.
std::string V1(const std::string& header, const std::string& data) {
  std::string bytes = "\x93NUMPY\x01\x00"s;
  bytes.push_back(static_cast<char>(header.size() & 0xff));
  bytes.push_back(static_cast<char>(header.size() >> 8));
  return bytes + header + data;
}

TEST(NpyTest, CorruptFilesRefused) {
  const std::string eight(8, '\0');
  struct Case {
    const char* what;
    std::string bytes;
    const char* message;
  };
  const Case cases[] = {
      {"empty", "", "magic"},
      {"bad magic", "\x93NUMPZ\x01\x00\x00\x00"s, "magic"},
      {"version 4", "\x93NUMPY\x04\x00\x00\x00"s, "version 4.0"},
      {"short length", "\x93NUMPY\x01\x00\x05"s, "truncated"},
      {"header past end", "\x93NUMPY\x01\x00\xff\x00{}"s, "truncated"},
      {"huge v2 header", "\x93NUMPY\x02\x00\xff\xff\xff\xff"s, "too long"},
      {"fortran",
       V1("{'descr': '<f8', 'fortran_order': True, 'shape': (1,), }", eight),
       "fortran_order True"},
      {"big endian",
       V1("{'descr': '>f8', 'fortran_order': False, 'shape': (1,), }", eight),
       "big-endian"},
      {"complex",
       V1("{'descr': '<c8', 'fortran_order': False, 'shape': (1,), }", eight),
       "not supported"},
      {"big-endian unicode",
       V1("{'descr': '>U2', 'fortran_order': False, 'shape': (1,), }", eight),
       "big-endian"},
      {"unicode without a length",
       V1("{'descr': '<U', 'fortran_order': False, 'shape': (1,), }", eight),
       "not supported"},
      {"unicode of zero",
       V1("{'descr': '<U0', 'fortran_order': False, 'shape': (1,), }", eight),
       "not supported"},
      {"unicode too long",
       V1("{'descr': '<U99999999', 'fortran_order': False, 'shape': (1,), }",
          eight),
       "longer than"},
      {"unicode short data",
       V1("{'descr': '<U3', 'fortran_order': False, 'shape': (1,), }", eight),
       "needs 12"},
      {"object",
       V1("{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", eight),
       "not supported"},
      {"structured",
       V1("{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (1,), }",
          eight),
       "expected a string"},
      {"not a tuple",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': (1), }", eight),
       "not a tuple"},
      {"negative",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': (-1,), }", eight),
       "integer"},
      {"missing key", V1("{'descr': '<f8', 'shape': (1,), }", eight),
       "needs the keys"},
      {"extra key",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), 'x': 1}",
          eight),
       "unexpected"},
      {"repeated key",
       V1("{'descr': '<f8', 'descr': '<f8', 'fortran_order': False, "
          "'shape': (1,)}",
          eight),
       "repeated"},
      {"trailing text",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), } x", eight),
       "after"},
      {"short data",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }", eight),
       "needs 16"},
      {"long data",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': (), }",
          eight + "x"),
       "needs 8"},
      {"overflow",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': "
          "(4294967296, 4294967296), }",
          eight),
       "overflows"},
      {"dim overflow",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': "
          "(99999999999999999999,), }",
          eight),
       "overflows"},
      {"non-ascii",
       V1("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }\xff",
          eight),
       "non-ASCII"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<NpyArray> array = ParseNpy(c.bytes);
    ASSERT_FALSE(array.ok()) << c.what;
    EXPECT_EQ(array.status().code(), absl::StatusCode::kInvalidArgument)
        << c.what;
    EXPECT_THAT(array.status().message(), HasSubstr(c.message))
        << c.what << ": " << array.status();
  }
}

TEST(NpyTest, EveryTruncationAndFlipHandled) {
  const std::vector<double> v = {1, 2, 3, 4, 5, 6};
  std::string bytes = SerializeNpy("<f8", {3, 2}, v.data(), 48);
  for (size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_FALSE(ParseNpy(absl::string_view(bytes).substr(0, n)).ok()) << n;
  }
  for (size_t pos = 0; pos < bytes.size(); ++pos) {
    for (int bit = 0; bit < 8; ++bit) {
      bytes[pos] ^= static_cast<char>(1 << bit);
      absl::StatusOr<NpyArray> array = ParseNpy(bytes);
      if (array.ok()) {
        EXPECT_TRUE(NpyAsDoubles(*array).ok());
      }
      bytes[pos] ^= static_cast<char>(1 << bit);
    }
  }
}

TEST(NpyTest, InvalidWritesRefused) {
  const float x[4] = {1, 2, 3, 4};
  EXPECT_EQ(SerializeNpy("<f4", {2, 2}, x, 12), "");
  EXPECT_EQ(SerializeNpy(">f4", {4}, x, 16), "");
  EXPECT_EQ(SerializeNpy("<c8", {2}, x, 16), "");
  EXPECT_EQ(SerializeNpy("<f4", {-4}, x, 16), "");
  EXPECT_EQ(SerializeNpyFloat({-1}, x), "");
  const absl::Status s = WriteNpy(TempPath("bad.npy"), "<f4", {2, 2}, x, 12);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("needs 16 bytes, given 12"));
  EXPECT_EQ(WriteNpy("/nonexistent/dir/x.npy", "<f4", {4}, x, 16).code(),
            absl::StatusCode::kInternal);
}

TEST(NpyTest, WriteThenRead) {
  const std::vector<int64_t> v = {3, 1, 4, 1, 5};
  const std::string path = TempPath("ints.npy");
  ASSERT_TRUE(WriteNpy(path, "<i8", {5}, v.data(), 40).ok());
  absl::StatusOr<NpyArray> array = ReadNpy(path);
  ASSERT_TRUE(array.ok()) << array.status();
  EXPECT_EQ(array->dtype, "<i8");
  EXPECT_THAT(*NpyAsDoubles(*array), ElementsAre(3, 1, 4, 1, 5));
  EXPECT_EQ(ReadNpy(TempPath("missing.npy")).status().code(),
            absl::StatusCode::kNotFound);
}

// Three arrays, written to `path` as an .npz.
std::vector<std::pair<std::string, std::string>> WriteTestNpz(
    const std::string& path) {
  const std::vector<float> a = {1.5f, -2.5f, 3.25f, 0.0f, 1e-3f, 7.0f};
  const std::vector<int64_t> b = {10, 20, 30};
  std::vector<uint8_t> big(100000);
  for (size_t i = 0; i < big.size(); ++i) big[i] = (i * 7919) & 0xff;
  std::vector<std::pair<std::string, std::string>> arrays = {
      {"joints", SerializeNpyFloat({2, 3}, a.data())},
      {"lengths", SerializeNpy("<i8", {3}, b.data(), 24)},
      {"bytes", SerializeNpy("|u1", {100000}, big.data(), big.size())},
  };
  const absl::Status s = WriteNpz(path, arrays);
  EXPECT_TRUE(s.ok()) << s;
  return arrays;
}

TEST(NpzTest, WritesAStoredZipOfNpyFiles) {
  const std::string path = TempPath("arrays.npz");
  const auto arrays = WriteTestNpz(path);
  const auto entries = testing::ReadStoredZip(ReadAll(path));
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_EQ(entries[0].first, "joints.npy");
  EXPECT_EQ(entries[1].first, "lengths.npy");
  EXPECT_EQ(entries[2].first, "bytes.npy");
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(entries[i].second, arrays[i].second);
    EXPECT_TRUE(ParseNpy(entries[i].second).ok());
  }
}

TEST(NpzTest, SerializeNpzIsWhatWriteNpzWrites) {
  const std::string path = TempPath("arrays_bytes.npz");
  const auto arrays = WriteTestNpz(path);
  absl::StatusOr<std::string> bytes = SerializeNpz(arrays);
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  EXPECT_EQ(*bytes, ReadAll(path));
  // A name that is no zip file name once ".npy" is added.
  EXPECT_EQ(SerializeNpz({{"../up", arrays[0].second}}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SerializeNpz({{"a", "not npy"}}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// The first Python that can import `module`, or "" (Python is only a
// test-time checker here).
std::string FindPython(const std::string& module) {
  for (const char* python : {"python3", "/usr/bin/python3"}) {
    const std::string probe =
        absl::StrCat(python, " -c 'import ", module, "' >/dev/null 2>&1");
    if (std::system(probe.c_str()) == 0) return python;
  }
  return "";
}

TEST(NpzTest, PythonZipfileAcceptsIt) {
  const std::string python = FindPython("zipfile");
  if (python.empty()) GTEST_SKIP() << "no python3; skipping";
  const std::string path = TempPath("arrays_zipfile.npz");
  WriteTestNpz(path);
  const std::string check = absl::StrCat(
      python, " -c \"import zipfile, sys; z = zipfile.ZipFile('", path,
      "'); sys.exit(z.testzip() is not None or z.namelist() != "
      "['joints.npy', 'lengths.npy', 'bytes.npy'])\"");
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

TEST(NpzTest, NumpyLoadsIt) {
  const std::string python = FindPython("numpy");
  if (python.empty()) GTEST_SKIP() << "numpy is not importable; skipping";
  const std::string path = TempPath("arrays_numpy.npz");
  WriteTestNpz(path);
  const std::string check = absl::StrCat(
      python, " -c \"import numpy as np, sys; d = np.load('", path,
      "'); ok = d['joints'].dtype == np.float32 and d['joints'].shape == (2, "
      "3) and d['joints'][1, 2] == 7.0 and d['lengths'].tolist() == [10, 20, "
      "30] and d['bytes'].shape == (100000,) and int(d['bytes'][1]) == 7919 "
      "% 256; sys.exit(0 if ok else 1)\"");
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

TEST(NpyTest, NumpyReadsOurNpy) {
  const std::string python = FindPython("numpy");
  if (python.empty()) GTEST_SKIP() << "numpy is not importable; skipping";
  const std::vector<double> v = {0.25, -1, 2, 3, 4, 5};
  const std::string path = TempPath("for_numpy.npy");
  ASSERT_TRUE(WriteNpy(path, "<f8", {3, 1, 2}, v.data(), 48).ok());
  const std::string check = absl::StrCat(
      python, " -c \"import numpy as np, sys; a = np.load('", path,
      "'); sys.exit(0 if a.shape == (3, 1, 2) and a.dtype == np.float64 and "
      "a[0, 0, 0] == 0.25 and a[2, 0, 1] == 5 else 1)\"");
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

TEST(NpzTest, InvalidInputsRefused) {
  const float x = 1.0f;
  const std::string good = SerializeNpyFloat({1}, &x);
  const std::string path = TempPath("bad.npz");
  EXPECT_EQ(WriteNpz(path, {{"a", good}, {"a", good}}).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteNpz(path, {{"", good}}).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteNpz(path, {{"a", "not npy"}}).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteNpz(path, {{"a", ""}}).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteNpz("/nonexistent/dir/x.npz", {{"a", good}}).code(),
            absl::StatusCode::kInternal);
  // An empty archive is valid.
  ASSERT_TRUE(WriteNpz(path, {}).ok());
  EXPECT_TRUE(testing::ReadStoredZip(ReadAll(path)).empty());
}

TEST(NpyTest, ReadsWhatNumpyWrites) {
  const std::string python = FindPython("numpy");
  if (python.empty()) GTEST_SKIP() << "numpy is not importable; skipping";
  const std::string dir = TempPath("from_numpy_");
  const std::string script = absl::StrCat(
      python, " -c \"import numpy as np; p = '", dir,
      "'; np.save(p + 'i4.npy', np.arange(6, dtype='<i4').reshape(2, 3)); "
      "np.save(p + 'u1.npy', np.array([1, 255], dtype=np.uint8)); "
      "np.save(p + 'b1.npy', np.array([True, False])); "
      "np.save(p + 'f2.npy', np.array([0.5, -3], dtype=np.float16)); "
      "np.save(p + 'scalar.npy', np.float32(2.5)); "
      "np.save(p + 'empty.npy', np.zeros((0, 4))); "
      "np.lib.format.write_array(open(p + 'v2.npy', 'wb'), "
      "np.ones((2, 2)), version=(2, 0)); "
      "np.save(p + 'fortran.npy', np.asfortranarray(np.ones((2, 3))))\"");
  ASSERT_EQ(std::system(script.c_str()), 0) << script;
  struct Case {
    const char* file;
    const char* dtype;
    std::vector<int64_t> shape;
    std::vector<double> values;
  };
  const Case cases[] = {
      {"i4.npy", "<i4", {2, 3}, {0, 1, 2, 3, 4, 5}},
      {"u1.npy", "|u1", {2}, {1, 255}},
      {"b1.npy", "|b1", {2}, {1, 0}},
      {"f2.npy", "<f2", {2}, {0.5, -3}},
      {"scalar.npy", "<f4", {}, {2.5}},
      {"empty.npy", "<f8", {0, 4}, {}},
      {"v2.npy", "<f8", {2, 2}, {1, 1, 1, 1}},
  };
  for (const Case& c : cases) {
    absl::StatusOr<NpyArray> array = ReadNpy(dir + c.file);
    ASSERT_TRUE(array.ok()) << c.file << ": " << array.status();
    EXPECT_EQ(array->dtype, c.dtype) << c.file;
    EXPECT_EQ(array->shape, c.shape) << c.file;
    EXPECT_EQ(*NpyAsDoubles(*array), c.values) << c.file;
  }
  // A 2-D Fortran-ordered array keeps fortran_order True: refused.
  EXPECT_THAT(ReadNpy(dir + "fortran.npy").status().message(),
              HasSubstr("fortran_order True"));
}

// Code points as UTF-32LE bytes.
std::string Utf32(const std::vector<char32_t>& chars) {
  std::string out;
  for (char32_t c : chars) {
    for (int b = 0; b < 4; ++b) out.push_back(static_cast<char>(c >> (8 * b)));
  }
  return out;
}

TEST(NpyUnicodeTest, ScalarRoundTrips) {
  const std::string bytes = SerializeNpyUnicodeScalar("neutral");
  ASSERT_FALSE(bytes.empty());
  absl::StatusOr<NpyArray> array = ParseNpy(bytes);
  ASSERT_TRUE(array.ok()) << array.status();
  EXPECT_EQ(array->dtype, "<U7");
  EXPECT_TRUE(array->shape.empty());
  EXPECT_EQ(std::string(array->data.begin(), array->data.end()),
            Utf32({'n', 'e', 'u', 't', 'r', 'a', 'l'}));
  EXPECT_EQ(*NpyUnicodeScalarAsUtf8(*array), "neutral");
  EXPECT_EQ(bytes.size() % 64, 28u);  // data after a 64-aligned header

  // Every UTF-8 length, and JSON text.
  for (const std::string& text :
       {"h\xc3\xa9llo \xe2\x9c\x93 \xf0\x9d\x84\x9e"s,
        "{\"schema\": \"mugl.smplx.v1\", \"seed\": \"7\"}"s, ""s}) {
    absl::StatusOr<NpyArray> a = ParseNpy(SerializeNpyUnicodeScalar(text));
    ASSERT_TRUE(a.ok()) << a.status();
    EXPECT_EQ(*NpyUnicodeScalarAsUtf8(*a), text);
  }
  // n counts code points, not bytes; '' is one NUL, as numpy's '<U1'.
  EXPECT_EQ(ParseNpy(SerializeNpyUnicodeScalar("\xc3\xa9t\xc3\xa9"))->dtype,
            "<U3");
  EXPECT_EQ(ParseNpy(SerializeNpyUnicodeScalar(""))->dtype, "<U1");
  // Text is not numbers.
  EXPECT_FALSE(NpyAsDoubles(*array).ok());
  EXPECT_FALSE(NpyAsFloats(*array).ok());
}

TEST(NpyUnicodeTest, InvalidUtf8Refused) {
  for (const std::string& bad :
       {"\x80"s, "a\xc3"s, "\xc0\x80"s, "\xe0\x80\x80"s,
        "\xed\xa0\x80"s /* surrogate */, "\xf4\x90\x80\x80"s /* > U+10FFFF */,
        "\xf8\x88\x80\x80\x80"s, "\xc3("s, "a\0b"s}) {
    EXPECT_EQ(SerializeNpyUnicodeScalar(bad), "") << absl::CHexEscape(bad);
  }
}

TEST(NpyUnicodeTest, ArraysOfTextRoundTrip) {
  // np.array(['ab', 'c']): '<U2', the shorter string NUL-padded.
  const std::string data = Utf32({'a', 'b', 'c', 0});
  const std::string bytes = SerializeNpy("<U2", {2}, data.data(), data.size());
  absl::StatusOr<NpyArray> array = ParseNpy(bytes);
  ASSERT_TRUE(array.ok()) << array.status();
  EXPECT_EQ(array->dtype, "<U2");
  EXPECT_THAT(array->shape, ElementsAre(2));
  EXPECT_EQ(std::string(array->data.begin(), array->data.end()), data);
  EXPECT_EQ(SerializeNpy("<U2", {2}, data.data(), data.size() - 1), "");
  EXPECT_EQ(SerializeNpy("=U2", {2}, data.data(), data.size()), bytes);
  EXPECT_EQ(SerializeNpy(">U2", {2}, data.data(), data.size()), "");
  // A 1-d array is no scalar.
  EXPECT_THAT(NpyUnicodeScalarAsUtf8(*array).status().message(),
              HasSubstr("0-d unicode"));
}

TEST(NpyUnicodeTest, BadScalarsRefused) {
  NpyArray array;
  array.dtype = "<U2";
  const std::string surrogate = Utf32({'a', 0xd800});
  array.data.assign(surrogate.begin(), surrogate.end());
  EXPECT_THAT(NpyUnicodeScalarAsUtf8(array).status().message(),
              HasSubstr("not a Unicode scalar value"));
  const std::string big = Utf32({0x110000, 0});
  array.data.assign(big.begin(), big.end());
  EXPECT_FALSE(NpyUnicodeScalarAsUtf8(array).ok());
  array.data.resize(4);
  EXPECT_THAT(NpyUnicodeScalarAsUtf8(array).status().message(),
              HasSubstr("needs 8"));
  array.dtype = "<f4";
  EXPECT_FALSE(NpyUnicodeScalarAsUtf8(array).ok());
  // Interior NULs stay, trailing ones go (numpy's str of the element).
  array.dtype = "<U4";
  const std::string inner = Utf32({'a', 0, 'b', 0});
  array.data.assign(inner.begin(), inner.end());
  EXPECT_EQ(*NpyUnicodeScalarAsUtf8(array), "a\0b"s);
}

TEST(NpyUnicodeTest, NumpyReadsOurText) {
  const std::string python = FindPython("numpy");
  if (python.empty()) GTEST_SKIP() << "numpy is not importable; skipping";
  const std::string gender = TempPath("gender.npy");
  const std::string text = TempPath("text.npy");
  const std::string pair = TempPath("pair.npy");
  std::ofstream(gender, std::ios::binary)
      << SerializeNpyUnicodeScalar("neutral");
  const std::string utf8 = "{\"a\": \"h\xc3\xa9 \xf0\x9d\x84\x9e\"}";
  std::ofstream(text, std::ios::binary) << SerializeNpyUnicodeScalar(utf8);
  const std::string data = Utf32({'a', 'b', 'c', 0});
  std::ofstream(pair, std::ios::binary)
      << SerializeNpy("<U2", {2}, data.data(), data.size());
  const std::string check = absl::StrCat(
      python, " -c \"import numpy as np, sys; g = np.load('", gender,
      "'); t = np.load('", text, "'); p = np.load('", pair,
      "'); ok = g.dtype == np.dtype('<U7') and g.shape == () and "
      "g[()] == 'neutral' and t[()].encode('utf-8') == bytes.fromhex('",
      absl::BytesToHexString(utf8),
      "') and t.dtype == np.dtype('<U13') and p.tolist() == ['ab', 'c']; "
      "sys.exit(0 if ok else 1)\"");
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

TEST(NpyUnicodeTest, ReadsNumpysText) {
  const std::string python = FindPython("numpy");
  if (python.empty()) GTEST_SKIP() << "numpy is not importable; skipping";
  const std::string dir = TempPath("text_from_numpy_");
  const std::string script =
      absl::StrCat(python, " -c \"import numpy as np; p = '", dir,
                   "'; np.save(p + 'g.npy', np.array('neutral')); "
                   "np.save(p + 'e.npy', np.array('')); "
                   "np.save(p + 'u.npy', np.array('\\u00e9\\U0001d11e')); "
                   "np.save(p + 'a.npy', np.array(['ab', 'c']))\"");
  ASSERT_EQ(std::system(script.c_str()), 0) << script;
  absl::StatusOr<NpyArray> g = ReadNpy(dir + "g.npy");
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->dtype, "<U7");
  EXPECT_EQ(*NpyUnicodeScalarAsUtf8(*g), "neutral");
  absl::StatusOr<NpyArray> e = ReadNpy(dir + "e.npy");
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->dtype, "<U1");
  EXPECT_EQ(*NpyUnicodeScalarAsUtf8(*e), "");
  absl::StatusOr<NpyArray> u = ReadNpy(dir + "u.npy");
  ASSERT_TRUE(u.ok()) << u.status();
  EXPECT_EQ(*NpyUnicodeScalarAsUtf8(*u), "\xc3\xa9\xf0\x9d\x84\x9e");
  absl::StatusOr<NpyArray> a = ReadNpy(dir + "a.npy");
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->dtype, "<U2");
  EXPECT_EQ(std::string(a->data.begin(), a->data.end()),
            Utf32({'a', 'b', 'c', 0}));
}

TEST(NpyHeaderInfoTest, ReadsHeadersWithoutData) {
  const double v[2] = {1, 2};
  const std::string bytes = SerializeNpy("<f8", {2}, v, sizeof(v));
  absl::StatusOr<size_t> size = NpyHeaderSize(bytes.substr(0, 10));
  ASSERT_TRUE(size.ok()) << size.status();
  EXPECT_EQ(*size, bytes.size() - 16);
  absl::StatusOr<NpyHeaderInfo> info =
      ParseNpyHeaderInfo(bytes.substr(0, *size));
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->dtype, "<f8");
  EXPECT_EQ(info->header_bytes, *size);
  EXPECT_EQ(info->data_bytes, 16u);
  EXPECT_FALSE(info->fortran_order);
  EXPECT_FALSE(ParseNpyHeaderInfo(bytes.substr(0, *size - 1)).ok());
  EXPECT_FALSE(NpyHeaderSize(bytes.substr(0, 9)).ok());
  // An object array: a header, but no dtype ParseNpy supports.
  const std::string object =
      V1("{'descr': '|O', 'fortran_order': False, 'shape': (), }", "junk");
  info = ParseNpyHeaderInfo(object);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->descr, "|O");
  EXPECT_EQ(info->dtype, "");
  EXPECT_THAT(info->unsupported, HasSubstr("not supported"));
  // Fortran order is reported, not refused.
  info = ParseNpyHeaderInfo(
      V1("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }", ""));
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_TRUE(info->fortran_order);
  EXPECT_EQ(info->data_bytes, 24u);
}

}  // namespace
}  // namespace mugl
