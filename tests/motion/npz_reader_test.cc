#include "motion/npz_reader.h"

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "motion/npy.h"
#include "motion/zip_archive.h"

namespace mugl {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::UnorderedElementsAre;
using std::string_literals::operator""s;

// Raw deflate (no zlib header), as zip's method 8.
std::string Deflate(const std::string& bytes) {
  z_stream z;
  std::memset(&z, 0, sizeof(z));
  EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY),
            Z_OK);
  std::string out(deflateBound(&z, bytes.size()), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = static_cast<uInt>(bytes.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

void PutLe(std::string* out, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out->push_back(static_cast<char>(v >> (8 * i)));
}

// One member of a hand-made archive; the sizes and CRC default to the true
// ones of `content` and may be overridden to build broken archives.
struct TestMember {
  std::string name;  // file name, e.g. "a.npy"
  std::string content;
  bool deflate = true;
  int64_t stated_size = -1;  // uncompressed size written, -1: the true one
  int64_t crc = -1;
  // What numpy.savez writes (force_zip64): the local header's sizes are
  // 0xffffffff with a Zip64 extra field holding the real ones.
  bool zip64_local = false;
  size_t drop_data_bytes = 0;  // the stored or deflated bytes cut short
};

// A zip archive written here independently of motion/zip_archive.cc.
std::string MakeZip(const std::vector<TestMember>& members) {
  std::string body, central;
  for (const TestMember& m : members) {
    std::string data = m.deflate ? Deflate(m.content) : m.content;
    data.resize(data.size() - std::min(data.size(), m.drop_data_bytes));
    const uint64_t size = m.stated_size >= 0
                              ? static_cast<uint64_t>(m.stated_size)
                              : m.content.size();
    const uint32_t crc =
        m.crc >= 0 ? static_cast<uint32_t>(m.crc) : ZipCrc32(m.content);
    const uint64_t offset = body.size();
    auto common = [&](std::string* out, bool local) {
      PutLe(out, 20, 2);                 // version needed
      PutLe(out, 0, 2);                  // flags
      PutLe(out, m.deflate ? 8 : 0, 2);  // method
      PutLe(out, 0, 2);                  // time
      PutLe(out, 0x21, 2);               // date
      PutLe(out, crc, 4);
      const bool z64 = local && m.zip64_local;
      PutLe(out, z64 ? 0xffffffff : data.size(), 4);
      PutLe(out, z64 ? 0xffffffff : size, 4);
      PutLe(out, m.name.size(), 2);
      PutLe(out, z64 ? 20 : 0, 2);  // extra field length
    };
    PutLe(&body, 0x04034b50, 4);
    common(&body, true);
    body += m.name;
    if (m.zip64_local) {
      PutLe(&body, 1, 2);
      PutLe(&body, 16, 2);
      PutLe(&body, size, 8);
      PutLe(&body, data.size(), 8);
    }
    body += data;
    PutLe(&central, 0x02014b50, 4);
    PutLe(&central, 20, 2);  // made by
    common(&central, false);
    PutLe(&central, 0, 2);  // comment
    PutLe(&central, 0, 2);  // disk
    PutLe(&central, 0, 2);  // internal attributes
    PutLe(&central, 0, 4);  // external attributes
    PutLe(&central, offset, 4);
    central += m.name;
  }
  std::string out = body + central;
  PutLe(&out, 0x06054b50, 4);
  PutLe(&out, 0, 2);
  PutLe(&out, 0, 2);
  PutLe(&out, members.size(), 2);
  PutLe(&out, members.size(), 2);
  PutLe(&out, central.size(), 4);
  PutLe(&out, body.size(), 4);
  PutLe(&out, 0, 2);
  return out;
}

std::string F8(const std::vector<int64_t>& shape,
               const std::vector<double>& v) {
  return SerializeNpy("<f8", shape, v.data(), v.size() * sizeof(double));
}

// An object array's .npy as numpy writes one ('|O', a pickle after the
// header): junk here, which must never be looked at.
std::string ObjectNpy() {
  std::string header = "{'descr': '|O', 'fortran_order': False, 'shape': (), }";
  header.append(64 - (10 + header.size() + 1) % 64, ' ');
  header += '\n';
  std::string bytes = "\x93NUMPY\x01\x00"s;
  bytes.push_back(static_cast<char>(header.size()));
  bytes.push_back(0);
  return bytes + header + "\x80\x02}q\x00(X\x05\x00\x00\x00pelvisq\x01K\x00u."s;
}

std::vector<double> Doubles(const NpyArray& array) {
  return *NpyAsDoubles(array);
}

struct Fixture {
  std::string a = F8({2, 3}, {1, 2, 3, 4, 5, 6});
  std::string b;
  std::string text = SerializeNpyUnicodeScalar("neutral");
  Fixture() {
    const int32_t ints[4] = {-1, 0, 7, 2147483647};
    b = SerializeNpy("<i4", {4}, ints, sizeof(ints));
  }
};

void ExpectFixture(const absl::flat_hash_map<std::string, NpyArray>& arrays) {
  ASSERT_EQ(arrays.size(), 3u);
  EXPECT_EQ(arrays.at("a").dtype, "<f8");
  EXPECT_THAT(arrays.at("a").shape, ElementsAre(2, 3));
  EXPECT_EQ(Doubles(arrays.at("a")), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(arrays.at("b").dtype, "<i4");
  EXPECT_EQ(Doubles(arrays.at("b")),
            (std::vector<double>{-1, 0, 7, 2147483647}));
  EXPECT_EQ(arrays.at("gender").dtype, "<U7");
  EXPECT_EQ(*NpyUnicodeScalarAsUtf8(arrays.at("gender")), "neutral");
}

TEST(NpzReaderTest, RoundTripsSerializeNpz) {
  const Fixture f;
  absl::StatusOr<std::string> npz =
      SerializeNpz({{"a", f.a}, {"b", f.b}, {"gender", f.text}});
  ASSERT_TRUE(npz.ok()) << npz.status();
  auto arrays = ParseNpz(*npz, "x.npz");
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  ExpectFixture(*arrays);
  // An empty archive is an empty map.
  arrays = ParseNpz(*SerializeNpz({}), "empty.npz");
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  EXPECT_TRUE(arrays->empty());
}

TEST(NpzReaderTest, ReadsDeflatedAndMixedMembers) {
  const Fixture f;
  const std::string npz = MakeZip({{"a.npy", f.a},
                                   {"b.npy", f.b, /*deflate=*/false},
                                   {"gender.npy", f.text}});
  auto arrays = ParseNpz(npz, "x.npz");
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  ExpectFixture(*arrays);
  // numpy.savez's Zip64 local headers.
  TestMember a{"a.npy", f.a}, b{"b.npy", f.b, false}, g{"gender.npy", f.text};
  a.zip64_local = b.zip64_local = g.zip64_local = true;
  arrays = ParseNpz(MakeZip({a, b, g}), "x.npz");
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  ExpectFixture(*arrays);
}

TEST(NpzReaderTest, LargeDeflatedMember) {
  std::vector<double> v(300000);
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<double>(i % 977);
  const std::string npy = F8({100000, 3}, v);
  auto arrays = ParseNpz(MakeZip({{"big.npy", npy}}), "big.npz");
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  EXPECT_EQ(Doubles(arrays->at("big")), v);
}

TEST(NpzReaderTest, EveryTruncationRefused) {
  const Fixture f;
  for (bool deflate : {false, true}) {
    const std::string npz =
        MakeZip({{"a.npy", f.a, deflate}, {"gender.npy", f.text, deflate}});
    ASSERT_TRUE(ParseNpz(npz, "x.npz").ok());
    for (size_t n = 0; n < npz.size(); ++n) {
      auto arrays = ParseNpz(npz.substr(0, n), "x.npz");
      EXPECT_EQ(arrays.status().code(), absl::StatusCode::kInvalidArgument)
          << n;
    }
  }
}

TEST(NpzReaderTest, TruncatedDeflateStreamRefused) {
  const Fixture f;
  // The deflated bytes cut short, the directory consistent with the cut.
  TestMember cut{"a.npy", f.a};
  cut.drop_data_bytes = 6;
  const std::string npz = MakeZip({cut});
  auto arrays = ParseNpz(npz, "cut.npz");
  EXPECT_EQ(arrays.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(arrays.status().message(), HasSubstr("cut.npz"));
  EXPECT_THAT(arrays.status().message(), HasSubstr("'a.npy'"));
  EXPECT_THAT(arrays.status().message(), HasSubstr("truncated"));
}

TEST(NpzReaderTest, BadCrcRefused) {
  const Fixture f;
  for (bool deflate : {false, true}) {
    TestMember m{"a.npy", f.a, deflate};
    m.crc = ZipCrc32(f.a) ^ 1;
    auto arrays = ParseNpz(MakeZip({m}), "crc.npz");
    EXPECT_EQ(arrays.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(arrays.status().message(), HasSubstr("'a.npy'"));
    EXPECT_THAT(arrays.status().message(), HasSubstr("CRC-32"));
  }
  // A flipped data byte in a stored member.
  std::string npz = MakeZip({{"a.npy", f.a, false}});
  npz[30 + 5 + f.a.size() - 1] ^= 0x40;
  EXPECT_THAT(ParseNpz(npz, "crc.npz").status().message(), HasSubstr("CRC-32"));
}

TEST(NpzReaderTest, MemberInflatingToOtherThanStatedRefused) {
  const Fixture f;
  // More: a valid .npy whose deflate stream goes on past it; the header and
  // the directory agree on the .npy's size.
  TestMember more{"a.npy", f.a + "and then some more bytes"};
  more.stated_size = static_cast<int64_t>(f.a.size());
  more.crc = ZipCrc32(f.a);
  auto arrays = ParseNpz(MakeZip({more}), "more.npz");
  EXPECT_EQ(arrays.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(arrays.status().message(), HasSubstr("more than the stated"));
  // Fewer: the stream ends before the stated size (and the header's).
  TestMember fewer{"a.npy", f.a.substr(0, f.a.size() - 8)};
  fewer.stated_size = static_cast<int64_t>(f.a.size());
  fewer.crc = ZipCrc32(f.a);
  arrays = ParseNpz(MakeZip({fewer}), "fewer.npz");
  EXPECT_EQ(arrays.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(arrays.status().message(), HasSubstr("fewer bytes"));
  // The directory disagreeing with the .npy header.
  TestMember lie{"a.npy", f.a};
  lie.stated_size = static_cast<int64_t>(f.a.size()) + 8;
  arrays = ParseNpz(MakeZip({lie}), "lie.npz");
  EXPECT_THAT(arrays.status().message(), HasSubstr("zip directory says"));
  // A tiny member claiming far more than deflate can give.
  TestMember bomb{"a.npy", f.a};
  bomb.stated_size = int64_t{3} << 30;
  arrays = ParseNpz(MakeZip({bomb}), "bomb.npz");
  EXPECT_EQ(arrays.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(arrays.status().message(), HasSubstr("more than deflate"));
}

TEST(NpzReaderTest, OnlyFilterAndUnsupportedMembers) {
  const Fixture f;
  const std::string npz = MakeZip({{"a.npy", f.a},
                                   {"joint2num.npy", ObjectNpy()},
                                   {"b.npy", f.b, false},
                                   {"part2num.npy", ObjectNpy(), false},
                                   {"notes.txt", "not an array", false}});
  // All: object arrays and non-.npy members are skipped silently.
  auto arrays = ParseNpz(npz, "m.npz");
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  std::vector<std::string> names;
  for (const auto& [name, array] : *arrays) names.push_back(name);
  EXPECT_THAT(names, UnorderedElementsAre("a", "b"));
  // Only some; a missing name is no error here.
  NpzReadOptions options;
  options.only = {"b", "missing"};
  arrays = ParseNpz(npz, "m.npz", options);
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  ASSERT_EQ(arrays->size(), 1u);
  EXPECT_EQ(arrays->at("b").dtype, "<i4");
  // A named object array is an error naming it.
  options.only = {"a", "joint2num"};
  arrays = ParseNpz(npz, "m.npz", options);
  EXPECT_EQ(arrays.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(arrays.status().message(), HasSubstr("m.npz"));
  EXPECT_THAT(arrays.status().message(), HasSubstr("joint2num.npy"));
  EXPECT_THAT(arrays.status().message(), HasSubstr("'|O'"));
  // Members not asked for are not read at all: a corrupt one is no error.
  TestMember broken{"broken.npy", f.a};
  broken.crc = 0;
  options.only = {"a"};
  EXPECT_TRUE(
      ParseNpz(MakeZip({{"a.npy", f.a}, broken}), "m.npz", options).ok());
  EXPECT_FALSE(ParseNpz(MakeZip({{"a.npy", f.a}, broken}), "m.npz").ok());
}

TEST(NpzReaderTest, CapRefusesBeforeInflating) {
  const Fixture f;
  const std::string npz =
      MakeZip({{"a.npy", f.a}, {"b.npy", f.b}});  // 48 + 16 data bytes
  NpzReadOptions options;
  options.max_total_bytes = 64;
  EXPECT_TRUE(ParseNpz(npz, "cap.npz", options).ok());
  options.max_total_bytes = 63;
  auto arrays = ParseNpz(npz, "cap.npz", options);
  EXPECT_EQ(arrays.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(arrays.status().message(), HasSubstr("limit of 63"));
  // Skipped members do not count.
  options.only = {"a"};
  options.max_total_bytes = 48;
  EXPECT_TRUE(ParseNpz(npz, "cap.npz", options).ok());
}

TEST(NpzReaderTest, MalformedArchivesRefused) {
  const Fixture f;
  struct Case {
    const char* what;
    std::string bytes;
    const char* message;
  };
  std::string repeated = MakeZip({{"a.npy", f.a}, {"a.npy", f.a}});
  std::string not_npy = MakeZip({{"a.npy", "not a npy file"}});
  std::string method = MakeZip({{"a.npy", f.a, false}});
  method[8] = 12;  // bzip2 in the local header
  const size_t central = method.find("PK\x01\x02");
  method[central + 10] = 12;
  std::string encrypted = MakeZip({{"a.npy", f.a, false}});
  encrypted[encrypted.find("PK\x01\x02") + 8] = 1;
  std::string renamed = MakeZip({{"a.npy", f.a, false}});
  renamed[30] = 'z';  // the local header's name
  const Case cases[] = {
      {"empty", "", "too short"},
      {"no end record", std::string(100, 'x'), "end-of-central-directory"},
      {"repeated", repeated, "repeated"},
      {"not npy", not_npy, "magic"},
      {"method", method, "compression method 12"},
      {"encrypted", encrypted, "encrypted"},
      {"renamed", renamed, "another name"},
  };
  for (const Case& c : cases) {
    auto arrays = ParseNpz(c.bytes, "bad.npz");
    EXPECT_EQ(arrays.status().code(), absl::StatusCode::kInvalidArgument)
        << c.what;
    EXPECT_THAT(arrays.status().message(), HasSubstr(c.message)) << c.what;
    EXPECT_THAT(arrays.status().message(), HasSubstr("bad.npz")) << c.what;
  }
}

TEST(NpzReaderTest, FortranOrderedMembersBecomeCOrder) {
  // (2, 3) stored column-major: a[i][j] = 10 i + j.
  std::string header =
      "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }";
  header.append(64 - (10 + header.size() + 1) % 64, ' ');
  header += '\n';
  std::string npy = "\x93NUMPY\x01\x00"s;
  npy.push_back(static_cast<char>(header.size()));
  npy.push_back(0);
  npy += header;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 2; ++i) {
      const double v = 10 * i + j;
      npy.append(reinterpret_cast<const char*>(&v), sizeof(v));
    }
  }
  auto arrays = ParseNpz(MakeZip({{"f.npy", npy}}), "f.npz");
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  EXPECT_EQ(Doubles(arrays->at("f")),
            (std::vector<double>{0, 1, 2, 10, 11, 12}));
}

TEST(NpzReaderTest, ReadNpzNamesTheFile) {
  const std::string path = ::testing::TempDir() + "/npz_reader_test_x.npz";
  const Fixture f;
  std::ofstream(path, std::ios::binary) << MakeZip({{"a.npy", f.a}});
  auto arrays = ReadNpz(path);
  ASSERT_TRUE(arrays.ok()) << arrays.status();
  EXPECT_EQ(arrays->size(), 1u);
  EXPECT_EQ(ReadNpz(path + ".missing").status().code(),
            absl::StatusCode::kNotFound);
  std::ofstream(path, std::ios::binary) << "PK junk";
  EXPECT_THAT(ReadNpz(path).status().message(), HasSubstr(path));
}

// numpy.savez and numpy.savez_compressed themselves, when numpy is installed.
TEST(NpzReaderTest, ReadsWhatNumpyWrites) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "no /usr/bin/python3 with numpy; skipping";
  }
  const std::string dir = ::testing::TempDir() + "/npz_reader_test_numpy_";
  const std::string script = absl::StrCat(
      "/usr/bin/python3 -c \"import numpy as np; p = '", dir,
      "'; d = dict(v=np.arange(12.0).reshape(4, 3), "
      "f=np.arange(6, dtype=np.uint32), g=np.array('neutral'), "
      "t=np.asfortranarray(np.arange(6, dtype=np.float32).reshape(2, 3)), "
      "o=np.array({'pelvis': 0}, dtype=object)); "
      "np.savez(p + 's.npz', **d); np.savez_compressed(p + 'c.npz', **d)\"");
  ASSERT_EQ(std::system(script.c_str()), 0) << script;
  for (const char* file : {"s.npz", "c.npz"}) {
    SCOPED_TRACE(file);
    auto arrays = ReadNpz(dir + file);
    ASSERT_TRUE(arrays.ok()) << arrays.status();
    EXPECT_EQ(arrays->size(), 4u);  // 'o' skipped
    EXPECT_THAT(arrays->at("v").shape, ElementsAre(4, 3));
    EXPECT_EQ(Doubles(arrays->at("v"))[7], 7.0);
    EXPECT_EQ(arrays->at("f").dtype, "<u4");
    EXPECT_EQ(*NpyUnicodeScalarAsUtf8(arrays->at("g")), "neutral");
    EXPECT_EQ(Doubles(arrays->at("t")),
              (std::vector<double>{0, 1, 2, 3, 4, 5}));
    NpzReadOptions options;
    options.only = {"o"};
    EXPECT_THAT(ReadNpz(dir + file, options).status().message(),
                HasSubstr("o.npy"));
  }
}

}  // namespace
}  // namespace mugl
