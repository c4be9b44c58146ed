#include "model/torch_file_reader.h"

#include <torch/serialize.h>
#include <torch/torch.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "model/pickle_reader.h"

namespace mugl {
namespace {

using ::testing::HasSubstr;
using std::string_literals::operator""s;
using Globals = std::vector<std::pair<std::string, std::string>>;

std::string SharedFile(const std::string& name) {
  return std::string(MUGL_SHARED_DIR) + "/" + name;
}

bool ReadAll(const std::string& path, std::string* out) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return false;
  out->assign(std::istreambuf_iterator<char>(file),
              std::istreambuf_iterator<char>());
  return true;
}

// Emits protocol-2 pickle opcodes.
class Pickler {
 public:
  Pickler& Proto() { return Raw("\x80\x02"); }
  Pickler& Raw(absl::string_view bytes) {
    out_.append(bytes.data(), bytes.size());
    return *this;
  }
  Pickler& Op(char op) {
    out_.push_back(op);
    return *this;
  }
  Pickler& Global(absl::string_view module, absl::string_view name) {
    return Raw(absl::StrCat("c", module, "\n", name, "\n"));
  }
  Pickler& Str(absl::string_view s) {
    Op('X');
    Le(s.size(), 4);
    return Raw(s);
  }
  Pickler& Int(int64_t v) {
    if (v >= 0 && v < 256) {
      Op('K');
      return Le(v, 1);
    }
    if (v >= INT32_MIN && v <= INT32_MAX) {
      Op('J');
      return Le(static_cast<uint32_t>(v), 4);
    }
    Op('\x8a');
    Le(8, 1);
    return Le(static_cast<uint64_t>(v), 8);
  }
  Pickler& IntTuple(const std::vector<int64_t>& values) {
    Op('(');
    for (int64_t v : values) Int(v);
    return Op('t');
  }
  Pickler& Le(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<char>(v >> (8 * i)));
    return *this;
  }
  Pickler& Stop() { return Op('.'); }
  const std::string& bytes() const { return out_; }

 private:
  std::string out_;
};

struct FakeTensor {
  std::string name;
  std::string storage_class;  // e.g. "FloatStorage"
  std::string key;
  int64_t storage_numel;
  int64_t offset;
  std::vector<int64_t> sizes;
  std::vector<int64_t> strides;
};

struct FakeStorage {
  std::string key;
  int64_t count;     // the element count written before the data
  std::string data;  // raw little-endian elements
};

std::string Header() {
  Pickler magic;
  magic.Proto().Raw("\x8a\x0a\x6c\xfc\x9c\x46\xf9\x20\x6a\xa8\x50\x19").Stop();
  Pickler version;
  version.Proto().Int(1001).Stop();
  Pickler sys_info;
  sys_info.Proto().Op('}').Op('(').Str("protocol_version").Int(1001);
  sys_info.Str("little_endian").Op('\x88').Op('u').Stop();
  return magic.bytes() + version.bytes() + sys_info.bytes();
}

// Legacy persistent ids end with view_metadata None; zip ones do not.
void AppendTensor(Pickler& p, const FakeTensor& t, bool legacy = true) {
  p.Str(t.name).Global("torch._utils", "_rebuild_tensor_v2").Op('(');
  p.Op('(').Str("storage").Global("torch", t.storage_class).Str(t.key);
  p.Str("cpu").Int(t.storage_numel);
  if (legacy) p.Op('N');
  p.Op('t').Op('Q');
  p.Int(t.offset).IntTuple(t.sizes).IntTuple(t.strides).Op('\x89');
  p.Global("collections", "OrderedDict").Op(')').Op('R').Op('t').Op('R');
}

std::string StateDictPickle(const std::vector<FakeTensor>& tensors,
                            bool legacy = true) {
  Pickler p;
  p.Proto().Global("collections", "OrderedDict").Op(')').Op('R').Op('(');
  for (const FakeTensor& t : tensors) AppendTensor(p, t, legacy);
  p.Op('u');
  // BUILD with a `_metadata` attribute, as torch.save writes.
  p.Op('}').Str("_metadata").Global("collections", "OrderedDict");
  p.Op(')').Op('R').Op('s').Op('b');
  return p.Stop().bytes();
}

std::string Tail(const std::vector<FakeStorage>& storages) {
  Pickler keys;
  keys.Proto().Op(']').Op('(');
  for (const FakeStorage& s : storages) keys.Str(s.key);
  keys.Op('e').Stop();
  Pickler data;
  for (const FakeStorage& s : storages) {
    data.Le(static_cast<uint64_t>(s.count), 8).Raw(s.data);
  }
  return keys.bytes() + data.bytes();
}

std::string LegacyFile(const std::vector<FakeTensor>& tensors,
                       const std::vector<FakeStorage>& storages) {
  return Header() + StateDictPickle(tensors) + Tail(storages);
}

template <typename T>
std::string RawOf(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()),
                     values.size() * sizeof(T));
}

FakeStorage FloatStorage(const std::string& key, std::vector<float> values) {
  return {key, static_cast<int64_t>(values.size()), RawOf(values)};
}

TEST(TorchFileReaderTest, SyntheticFloatAndLong) {
  const std::string file =
      LegacyFile({{"w", "FloatStorage", "k1", 6, 0, {2, 3}, {3, 1}},
                  {"n", "LongStorage", "k2", 1, 0, {}, {}}},
                 {FloatStorage("k1", {1, 2, 3, 4, 5, 6}),
                  {"k2", 1, RawOf(std::vector<int64_t>{42})}});
  absl::StatusOr<StateDict> sd = ParseTorchStateDict(file);
  ASSERT_TRUE(sd.ok()) << sd.status();
  ASSERT_EQ(sd->size(), 2u);
  EXPECT_EQ((*sd)[0].first, "w");
  const torch::Tensor& w = (*sd)[0].second;
  EXPECT_EQ(w.dtype(), torch::kFloat32);
  EXPECT_EQ(w.sizes(), torch::IntArrayRef({2, 3}));
  EXPECT_TRUE(w.is_contiguous());
  EXPECT_FALSE(w.requires_grad());
  EXPECT_FLOAT_EQ(w[1][2].item<float>(), 6.0f);
  EXPECT_EQ((*sd)[1].first, "n");
  const torch::Tensor& n = (*sd)[1].second;
  EXPECT_EQ(n.dtype(), torch::kInt64);
  EXPECT_EQ(n.dim(), 0);
  EXPECT_EQ(n.item<int64_t>(), 42);
}

TEST(TorchFileReaderTest, NonContiguousAndSharedStorages) {
  const std::string file =
      LegacyFile({{"a", "FloatStorage", "s", 6, 0, {2, 3}, {3, 1}},
                  {"t", "FloatStorage", "s", 6, 0, {3, 2}, {1, 3}},
                  {"row", "FloatStorage", "s", 6, 3, {3}, {1}},
                  {"empty", "FloatStorage", "s", 6, 6, {0, 4}, {4, 1}},
                  {"d", "DoubleStorage", "dd", 2, 0, {2}, {1}}},
                 {FloatStorage("s", {0, 1, 2, 3, 4, 5}),
                  {"dd", 2, RawOf(std::vector<double>{0.5, -2.0})}});
  absl::StatusOr<StateDict> sd = ParseTorchStateDict(file);
  ASSERT_TRUE(sd.ok()) << sd.status();
  ASSERT_EQ(sd->size(), 5u);
  const torch::Tensor& a = (*sd)[0].second;
  const torch::Tensor& t = (*sd)[1].second;
  const torch::Tensor& row = (*sd)[2].second;
  EXPECT_TRUE(t.is_contiguous());
  EXPECT_TRUE(torch::equal(t, a.t()));
  EXPECT_TRUE(torch::equal(row, a[1]));
  EXPECT_EQ((*sd)[3].second.sizes(), torch::IntArrayRef({0, 4}));
  EXPECT_EQ((*sd)[4].second.dtype(), torch::kFloat64);
  EXPECT_DOUBLE_EQ((*sd)[4].second[1].item<double>(), -2.0);
  // Every tensor owns its memory.
  a.fill_(7.0f);
  EXPECT_FLOAT_EQ(row[0].item<float>(), 3.0f);
  EXPECT_FLOAT_EQ(t[0][0].item<float>(), 0.0f);
}

TEST(TorchFileReaderTest, PlainDictAccepted) {
  Pickler p;
  p.Proto().Op('}').Op('(');
  AppendTensor(p, {"x", "FloatStorage", "k", 1, 0, {1}, {1}});
  p.Op('u').Stop();
  const std::string file =
      Header() + p.bytes() + Tail({FloatStorage("k", {3.5f})});
  absl::StatusOr<StateDict> sd = ParseTorchStateDict(file);
  ASSERT_TRUE(sd.ok()) << sd.status();
  ASSERT_EQ(sd->size(), 1u);
  EXPECT_FLOAT_EQ((*sd)[0].second[0].item<float>(), 3.5f);
}

absl::Status ParseStateDictPickle(const std::string& pickle,
                                  const std::vector<FakeStorage>& storages) {
  return ParseTorchStateDict(Header() + pickle + Tail(storages)).status();
}

TEST(TorchFileReaderTest, ForbiddenGlobalRefused) {
  Pickler p;
  p.Proto().Global("os", "system").Str("echo hi").Op('\x85').Op('R').Stop();
  const absl::Status s = ParseStateDictPickle(p.bytes(), {});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("'os.system' is not allowed"));
  EXPECT_THAT(s.message(), HasSubstr("GLOBAL"));
}

TEST(TorchFileReaderTest, UnsupportedOpcodeNamedWithOffset) {
  Pickler p;
  p.Proto().Raw("G\x3f\xf0\0\0\0\0\0\0"s).Stop();  // BINFLOAT 1.0
  const std::string header = Header();
  const absl::Status s = ParseStateDictPickle(p.bytes(), {});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("BINFLOAT"));
  EXPECT_THAT(s.message(),
              HasSubstr(absl::StrCat("offset ", header.size() + 2)));
}

TEST(TorchFileReaderTest, HugeStorageRefusedWithoutAllocating) {
  const int64_t huge = int64_t{1} << 40;
  // A tensor the size of the storage: refused before the data is looked at.
  absl::Status s =
      ParseTorchStateDict(
          LegacyFile({{"x", "FloatStorage", "k", huge, 0, {huge}, {1}}},
                     {{"k", huge, "abcd"}}))
          .status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  // A small tensor in a huge storage: refused when the data is missing.
  s = ParseTorchStateDict(
          LegacyFile({{"x", "FloatStorage", "k", huge, 0, {1}, {1}}},
                     {{"k", huge, "abcd"}}))
          .status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(s.message(), HasSubstr("truncated"));
}

TEST(TorchFileReaderTest, BadTensorGeometryRefused) {
  const std::vector<FakeStorage> storage = {FloatStorage("k", {1, 2, 3, 4})};
  struct Case {
    const char* what;
    FakeTensor tensor;
    const char* message;
  };
  const Case cases[] = {
      {"too big", {"x", "FloatStorage", "k", 4, 0, {2, 3}, {3, 1}}, "reaches"},
      {"offset", {"x", "FloatStorage", "k", 4, 2, {3}, {1}}, "reaches"},
      {"stride 0", {"x", "FloatStorage", "k", 4, 0, {100}, {0}}, "elements"},
      {"negative size",
       {"x", "FloatStorage", "k", 4, 0, {-1}, {1}},
       "negative"},
      {"negative stride",
       {"x", "FloatStorage", "k", 4, 3, {2}, {-1}},
       "negative"},
      {"rank mismatch",
       {"x", "FloatStorage", "k", 4, 0, {2, 2}, {1}},
       "lengths"},
      {"overflow",
       {"x", "FloatStorage", "k", 4, 0, {1 << 30, 1 << 30, 1 << 30}, {0, 0, 0}},
       "overflow"},
      {"type mismatch", {"x", "LongStorage", "k", 4, 0, {1}, {1}}, "truncated"},
      {"numel mismatch", {"x", "FloatStorage", "k", 3, 0, {1}, {1}}, "holds"},
  };
  for (const Case& c : cases) {
    const absl::Status s =
        ParseTorchStateDict(LegacyFile({c.tensor}, storage)).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.what;
    EXPECT_THAT(s.message(), HasSubstr(c.message)) << c.what << ": " << s;
  }
}

TEST(TorchFileReaderTest, StorageListProblemsRefused) {
  const FakeTensor x = {"x", "FloatStorage", "k", 1, 0, {1}, {1}};
  const FakeStorage k = FloatStorage("k", {1});
  // Missing, repeated, unknown key; trailing bytes; wrong count.
  EXPECT_FALSE(ParseTorchStateDict(LegacyFile({x}, {})).ok());
  EXPECT_FALSE(ParseTorchStateDict(LegacyFile({x}, {k, k})).ok());
  EXPECT_FALSE(
      ParseTorchStateDict(LegacyFile({x}, {k, FloatStorage("z", {1})})).ok());
  EXPECT_THAT(
      ParseTorchStateDict(LegacyFile({x}, {k}) + "x").status().message(),
      HasSubstr("unexpected bytes"));
  EXPECT_FALSE(
      ParseTorchStateDict(LegacyFile({x}, {{"k", 2, RawOf<float>({1, 2})}}))
          .ok());
  EXPECT_TRUE(ParseTorchStateDict(LegacyFile({x}, {k})).ok());
}

TEST(TorchFileReaderTest, NonTensorValueRefused) {
  Pickler p;
  p.Proto().Op('}').Str("x").Int(3).Op('s').Stop();
  const absl::Status s = ParseStateDictPickle(p.bytes(), {});
  EXPECT_THAT(s.message(), HasSubstr("'x' is not a tensor"));
}

TEST(TorchFileReaderTest, NotAPyTorchFile) {
  for (const std::string& bytes :
       {std::string(), std::string("hello world"), std::string("\x80"),
        std::string("\x80\x03", 2), std::string("PK\x05\x06", 4)}) {
    const absl::Status s = ParseTorchStateDict(bytes).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(s.message(), HasSubstr("not a PyTorch file"));
  }
  EXPECT_EQ(ReadTorchStateDict("/nonexistent/file.pt").status().code(),
            absl::StatusCode::kNotFound);
}

// Runs one pickle through a PickleReader that allows OrderedDict only.
absl::StatusOr<const PickleObject*> LoadOne(PickleReader& reader,
                                            const std::string& bytes) {
  size_t pos = 0;
  return reader.Load(bytes, &pos);
}

TEST(PickleReaderTest, ValuesAndDictSemantics) {
  PickleReader reader(Globals{{"collections", "OrderedDict"}});
  Pickler p;
  p.Proto().Op('}').Op('(');
  p.Str("a").Int(-5);
  p.Str("b").Raw("\x8a\x01\xff");  // LONG1 -1
  p.Str("c").Raw("\x8a\x00"s);     // LONG1 0
  p.Str("a").Int(int64_t{1} << 40);
  p.Int(1).Op('\x88');
  p.Op('\x88').Op('N');  // True == 1 replaces the int key 1
  p.Str("d").Raw("\x8a\x09\0\0\0\0\0\0\0\x80\0"s);  // 2^63: a big int
  p.Str("e").Raw("M\x34\x12");
  p.Op('u').Stop();
  absl::StatusOr<const PickleObject*> root = LoadOne(reader, p.bytes());
  ASSERT_TRUE(root.ok()) << root.status();
  const PickleObject& d = **root;
  ASSERT_EQ(d.kind, PickleObject::Kind::kDict);
  ASSERT_EQ(d.entries.size(), 6u);
  EXPECT_EQ(FindPickleDictStr(d, "a")->int_value, int64_t{1} << 40);
  EXPECT_EQ(d.entries[0].first->str, "a");  // replaced in place
  EXPECT_EQ(FindPickleDictStr(d, "b")->int_value, -1);
  EXPECT_EQ(FindPickleDictStr(d, "c")->int_value, 0);
  EXPECT_EQ(d.entries[3].second->kind, PickleObject::Kind::kNone);
  EXPECT_EQ(FindPickleDictStr(d, "d")->kind, PickleObject::Kind::kBigInt);
  EXPECT_EQ(FindPickleDictStr(d, "e")->int_value, 0x1234);
}

TEST(PickleReaderTest, MalformedPicklesRefused) {
  struct Case {
    const char* what;
    std::string bytes;
    absl::StatusCode code;
    const char* message;
  };
  const auto inv = absl::StatusCode::kInvalidArgument;
  const auto res = absl::StatusCode::kResourceExhausted;
  const Case cases[] = {
      {"empty", "", inv, "no STOP"},
      {"no stop", "\x80\x02N", inv, "no STOP"},
      {"protocol 4", "\x80\x04N.", inv, "protocol 4"},
      {"underflow", "\x80\x02N\x86.", inv, "underflow"},
      {"underflow past mark", "\x80\x02N(\x85.", inv, "underflow"},
      {"missing memo", "\x80\x02h\x05.", inv, "memo key 5"},
      {"put on empty", "\x80\x02q\x00N."s, inv, "underflow"},
      {"unclosed mark", "\x80\x02(N.", inv, "unclosed MARK"},
      {"two values", "\x80\x02NN.", inv, "exactly 1"},
      {"huge string", "\x80\x02X\xff\xff\xff\xff", res, "longer than"},
      {"short string", "\x80\x02X\x05\0\0\0ab."s, inv, "truncated"},
      {"bad utf8", "\x80\x02X\x02\0\0\0\xc3\x28."s, inv, "UTF-8"},
      {"setitem on list", "\x80\x02]NNs.", inv, "not a dict"},
      {"appends on dict", "\x80\x02}(Ne.", inv, "not a list"},
      {"odd setitems", "\x80\x02}(Nu.", inv, "odd"},
      {"tuple key", "\x80\x02})Ns.", inv, "key type"},
      {"reduce of non-global", "\x80\x02N)R.", inv, "not a global"},
      {"ordered dict args",
       "\x80\x02"
       "ccollections\nOrderedDict\n"
       "N\x85R.",
       inv, "with arguments"},
      {"build on list", "\x80\x02]}b.", inv, "only a dict"},
      {"append", "\x80\x02]Na.", inv, "APPEND ('a', 0x61) at offset 4"},
      {"unknown opcode", "\x80\x02\xff.", inv, "unknown opcode 0xff"},
      {"global no newline",
       "\x80\x02"
       "ccollections",
       inv, "truncated"},
      {"global too long",
       "\x80\x02"
       "c" +
           std::string(300, 'a') + "\nb\n.",
       inv, "longer than"},
      {"deep marks", "\x80\x02" + std::string(5000, '('), res, "MARKs"},
  };
  for (const Case& c : cases) {
    PickleReader reader(Globals{{"collections", "OrderedDict"}});
    absl::StatusOr<const PickleObject*> root = LoadOne(reader, c.bytes);
    ASSERT_FALSE(root.ok()) << c.what;
    EXPECT_EQ(root.status().code(), c.code) << c.what << ": " << root.status();
    EXPECT_THAT(root.status().message(), HasSubstr(c.message))
        << c.what << ": " << root.status();
  }
}

TEST(PickleReaderTest, LimitsAndCycles) {
  PickleLimits limits;
  limits.max_stack = 100;
  limits.max_memo = 10;
  limits.max_objects = 1000;
  {
    PickleReader reader(Globals{}, limits);
    std::string bytes = "\x80\x02";
    for (int i = 0; i < 200; ++i) bytes += "N";
    EXPECT_EQ(LoadOne(reader, bytes).status().code(),
              absl::StatusCode::kResourceExhausted);
  }
  {
    PickleReader reader(Globals{}, limits);
    std::string bytes = "\x80\x02N";
    for (int i = 0; i < 20; ++i) bytes += std::string("q") + char(i);
    EXPECT_EQ(LoadOne(reader, bytes + ".").status().code(),
              absl::StatusCode::kResourceExhausted);
  }
  {
    PickleReader reader(Globals{}, limits);
    std::string bytes = "\x80\x02";
    for (int i = 0; i < 1100; ++i) bytes += "N0";  // POP is refused anyway
    EXPECT_FALSE(LoadOne(reader, bytes).ok());
    std::string many = "\x80\x02](";
    for (int i = 0; i < 1100; ++i) many += (i % 50 == 49) ? "e](" : "N";
    EXPECT_EQ(LoadOne(reader, many).status().code(),
              absl::StatusCode::kResourceExhausted);
  }
  {
    // A list that contains itself, and a dict that is its own value.
    PickleReader reader(Globals{});
    absl::StatusOr<const PickleObject*> root =
        LoadOne(reader,
                "\x80\x02]q\x00(h\x00h\x00"
                "e}q\x01X\x01\0\0\0kh\x01sl."s);
    EXPECT_FALSE(root.ok());  // 'l' (LIST) is not supported
    root = LoadOne(reader,
                   "\x80\x02]q\x00(h\x00h\x00"
                   "e."s);
    ASSERT_TRUE(root.ok()) << root.status();
    EXPECT_EQ((*root)->items.size(), 2u);
    EXPECT_EQ((*root)->items[0], *root);
  }
}

// --- Zip archives, made here (independently of the library's zip code). ---

uint32_t BitwiseCrc32(absl::string_view bytes) {
  uint32_t crc = 0xffffffffu;
  for (char c : bytes) {
    crc ^= static_cast<unsigned char>(c);
    for (int k = 0; k < 8; ++k) {
      crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
  }
  return ~crc;
}

struct ZipOptions {
  uint16_t method = 0;
  bool bad_crc = false;
};

// A stored zip of `records`, laid out as torch.save does (a local extra
// field, sizes in the central directory).
std::string MakeZip(
    const std::vector<std::pair<std::string, std::string>>& records,
    ZipOptions options = {}) {
  Pickler out, central;
  for (const auto& [name, data] : records) {
    const uint32_t crc = BitwiseCrc32(data) ^ (options.bad_crc ? 1u : 0u);
    const uint64_t offset = out.bytes().size();
    out.Le(0x04034b50, 4).Le(20, 2).Le(0, 2).Le(options.method, 2).Le(0, 4);
    out.Le(crc, 4).Le(data.size(), 4).Le(data.size(), 4);
    out.Le(name.size(), 2).Le(4, 2).Raw(name).Raw("FB\0\0"s).Raw(data);
    central.Le(0x02014b50, 4).Le(20, 2).Le(20, 2).Le(0, 2);
    central.Le(options.method, 2).Le(0, 4).Le(crc, 4).Le(data.size(), 4);
    central.Le(data.size(), 4).Le(name.size(), 2).Le(0, 2).Le(0, 2);
    central.Le(0, 2).Le(0, 2).Le(0, 4).Le(offset, 4).Raw(name);
  }
  Pickler end;
  end.Le(0x06054b50, 4).Le(0, 2).Le(0, 2).Le(records.size(), 2);
  end.Le(records.size(), 2).Le(central.bytes().size(), 4);
  end.Le(out.bytes().size(), 4).Le(0, 2);
  return out.bytes() + central.bytes() + end.bytes();
}

const std::vector<FakeTensor> kZipTensors = {
    {"w", "FloatStorage", "0", 6, 0, {3, 2}, {1, 3}},
    {"n", "LongStorage", "1", 1, 0, {}, {}},
};

std::vector<std::pair<std::string, std::string>> ZipRecords(
    const std::string& pickle) {
  return {{"archive/data.pkl", pickle},
          {"archive/data/0", RawOf<float>({0, 1, 2, 3, 4, 5})},
          {"archive/data/1", RawOf<int64_t>({9})},
          {"archive/version", "3\n"}};
}

TEST(TorchZipTest, SyntheticArchive) {
  absl::StatusOr<StateDict> sd = ParseTorchStateDict(
      MakeZip(ZipRecords(StateDictPickle(kZipTensors, /*legacy=*/false))));
  ASSERT_TRUE(sd.ok()) << sd.status();
  ASSERT_EQ(sd->size(), 2u);
  EXPECT_EQ((*sd)[0].first, "w");
  EXPECT_TRUE((*sd)[0].second.is_contiguous());
  EXPECT_FLOAT_EQ((*sd)[0].second[0][1].item<float>(), 3.0f);
  EXPECT_EQ((*sd)[1].second.item<int64_t>(), 9);
}

TEST(TorchZipTest, PlainDictAndMetadataArgument) {
  Pickler p;
  p.Proto().Op('}').Op('(');
  // _rebuild_tensor_v2 with newer PyTorch's seventh argument, None.
  p.Str("x").Global("torch._utils", "_rebuild_tensor_v2").Op('(');
  p.Op('(').Str("storage").Global("torch", "LongStorage").Str("1");
  p.Str("cpu").Int(1).Op('t').Op('Q').Int(0).IntTuple({1}).IntTuple({1});
  p.Op('\x88').Op('}').Op('N').Op('t').Op('R');
  p.Op('u').Stop();
  auto records = ZipRecords(p.bytes());
  absl::StatusOr<StateDict> sd = ParseTorchStateDict(MakeZip(records));
  ASSERT_TRUE(sd.ok()) << sd.status();
  ASSERT_EQ(sd->size(), 1u);
  EXPECT_EQ((*sd)[0].second[0].item<int64_t>(), 9);
  EXPECT_FALSE((*sd)[0].second.requires_grad());
}

TEST(TorchZipTest, HostileArchivesRefused) {
  const std::string good = StateDictPickle(kZipTensors, /*legacy=*/false);
  struct Case {
    const char* what;
    std::string zip;
    const char* message;
  };
  auto with = [&](const std::string& pickle) {
    return MakeZip(ZipRecords(pickle));
  };
  auto records = ZipRecords(good);
  auto missing = records;
  missing.erase(missing.begin() + 2);
  auto short_storage = records;
  short_storage[1].second.pop_back();
  auto duplicated = records;
  duplicated.push_back(records[1]);
  auto big_endian = records;
  big_endian.push_back({"archive/byteorder", "big"});
  auto no_folder = records;
  no_folder.insert(no_folder.begin(), {"data.pkl", good});
  ZipOptions deflated;
  deflated.method = 8;
  ZipOptions bad_crc;
  bad_crc.bad_crc = true;
  const std::string zip = MakeZip(records);
  const Case cases[] = {
      {"beyond storage",
       with(StateDictPickle({{"w", "FloatStorage", "0", 6, 0, {16, 2}, {2, 1}}},
                            false)),
       "reaches"},
      {"legacy pid in zip", with(StateDictPickle(kZipTensors, true)),
       "5-tuple"},
      {"reduce on empty stack", with("\x80\x02R."), "underflow"},
      {"forbidden global",
       with("\x80\x02"
            "cos\nsystem\n."),
       "not allowed"},
      {"trailing bytes", with(good + "x"), "after its STOP"},
      {"not a dict", with("\x80\x02K\x05."), "not a state dict"},
      {"missing storage", MakeZip(missing), "'1' has no data"},
      {"short storage", MakeZip(short_storage), "holds 23 bytes"},
      {"duplicate record", MakeZip(duplicated), "repeated"},
      {"big-endian", MakeZip(big_endian), "big-endian"},
      {"no folder", MakeZip(no_folder), "not in a folder"},
      {"compressed", MakeZip(records, deflated), "compressed"},
      {"bad crc", MakeZip(records, bad_crc), "CRC-32"},
      {"no end record", zip.substr(0, zip.size() - 1), "end-of-central"},
  };
  for (const Case& c : cases) {
    const absl::Status s = ParseTorchStateDict(c.zip).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.what << s;
    EXPECT_THAT(s.message(), HasSubstr(c.message)) << c.what << ": " << s;
    EXPECT_THAT(s.message(), HasSubstr("zip torch file")) << c.what;
  }
}

TEST(TorchZipTest, MutatedArchivesNeverCrash) {
  const std::string pickle = StateDictPickle(kZipTensors, /*legacy=*/false);
  const std::string zip = MakeZip(ZipRecords(pickle));
  int ok = 0;
  // Every truncation, and every byte of the archive flipped.
  for (size_t n = 0; n < zip.size(); ++n) {
    EXPECT_FALSE(ParseTorchStateDict(absl::string_view(zip).substr(0, n)).ok());
  }
  std::string mutated = zip;
  for (size_t pos = 0; pos < zip.size(); ++pos) {
    for (unsigned char mask : {0x01, 0x80, 0xff}) {
      mutated[pos] = static_cast<char>(zip[pos] ^ mask);
      ok += ParseTorchStateDict(mutated).ok();
      mutated[pos] = zip[pos];
    }
  }
  // The pickle mutated with valid CRCs, so that its contents are parsed.
  for (size_t pos = 0; pos < pickle.size(); ++pos) {
    for (unsigned char mask : {0x01, 0x02, 0x10, 0x80, 0xff}) {
      std::string p = pickle;
      p[pos] = static_cast<char>(p[pos] ^ mask);
      absl::StatusOr<StateDict> sd =
          ParseTorchStateDict(MakeZip(ZipRecords(p)));
      if (sd.ok()) {
        ++ok;
      } else {
        EXPECT_NE(sd.status().code(), absl::StatusCode::kInternal)
            << sd.status();
      }
    }
  }
  EXPECT_GT(ok, 0);
}

// --- The published files. ---

class PublishedFilesTest : public ::testing::Test {
 protected:
  void Load(const std::string& name, std::string* bytes) {
    if (!ReadAll(SharedFile(name), bytes)) {
      GTEST_SKIP() << SharedFile(name) << " is absent; skipping";
    }
  }
};

TEST_F(PublishedFilesTest, LegacyCheckpoint) {
  std::string bytes;
  Load("model_199.pt", &bytes);
  if (IsSkipped()) return;
  absl::StatusOr<StateDict> sd = ReadTorchStateDict(SharedFile("model_199.pt"));
  ASSERT_TRUE(sd.ok()) << sd.status();
  ASSERT_EQ(sd->size(), 220u);
  EXPECT_EQ(sd->front().first, "z_pre");
  EXPECT_EQ(sd->front().second.sizes(), torch::IntArrayRef({1, 240, 352}));
  int64_t total = 0;
  int num_batches_tracked = 0;
  const torch::Tensor* decoder_weight = nullptr;
  for (const auto& [name, tensor] : *sd) {
    total += tensor.numel();
    EXPECT_TRUE(tensor.is_contiguous()) << name;
    EXPECT_EQ(tensor.device(), torch::kCPU) << name;
    if (absl::EndsWith(name, "num_batches_tracked")) {
      ++num_batches_tracked;
      EXPECT_EQ(tensor.dim(), 0) << name;
      EXPECT_EQ(tensor.dtype(), torch::kInt64) << name;
    } else {
      EXPECT_EQ(tensor.dtype(), torch::kFloat32) << name;
    }
    if (name == "decoder.weight") decoder_weight = &tensor;
  }
  // The README's 923,914 parameters count the 24 num_batches_tracked too.
  EXPECT_EQ(num_batches_tracked, 24);
  EXPECT_EQ(total, 923914);
  ASSERT_NE(decoder_weight, nullptr);
  EXPECT_EQ(decoder_weight->sizes(), torch::IntArrayRef({288, 88}));
  EXPECT_TRUE(torch::isfinite(*decoder_weight).all().item<bool>());
  EXPECT_GT(decoder_weight->abs().sum().item<float>(), 0.0f);
}

TEST_F(PublishedFilesTest, ZipGoldenFile) {
  std::string bytes;
  Load("golden-decode-seed1234.pt", &bytes);
  if (IsSkipped()) return;
  absl::StatusOr<StateDict> sd = ParseTorchStateDict(bytes);
  ASSERT_TRUE(sd.ok()) << sd.status();
  std::vector<std::string> names;
  for (const auto& [name, tensor] : *sd) {
    names.push_back(name);
    EXPECT_TRUE(tensor.is_contiguous()) << name;
    EXPECT_FALSE(tensor.requires_grad()) << name;
  }
  EXPECT_EQ(names.front(), "z");  // file order, not sorted
  auto find = [&](const std::string& name) -> const torch::Tensor* {
    for (const auto& entry : *sd) {
      if (entry.first == name) return &entry.second;
    }
    return nullptr;
  };
  ASSERT_NE(find("z"), nullptr);
  EXPECT_EQ(find("z")->sizes(), torch::IntArrayRef({16, 352}));
  EXPECT_EQ(find("z")->dtype(), torch::kFloat32);
  ASSERT_NE(find("cls"), nullptr);
  EXPECT_EQ(find("cls")->sizes(), torch::IntArrayRef({16}));
  EXPECT_EQ(find("cls")->dtype(), torch::kInt64);
  ASSERT_NE(find("rot6d"), nullptr);
  EXPECT_EQ(find("rot6d")->sizes(), torch::IntArrayRef({16, 64, 288}));

  // The same tensors as LibTorch's own reader gives (fine on this trusted
  // file; the library does not use it because it is unsafe on hostile ones).
  const c10::IValue theirs =
      torch::pickle_load(std::vector<char>(bytes.begin(), bytes.end()));
  ASSERT_TRUE(theirs.isGenericDict());
  const c10::Dict<c10::IValue, c10::IValue> dict = theirs.toGenericDict();
  ASSERT_EQ(dict.size(), sd->size());
  size_t i = 0;
  for (const auto& entry : dict) {
    EXPECT_EQ(entry.key().toStringRef(), (*sd)[i].first);
    EXPECT_TRUE(torch::equal(entry.value().toTensor(), (*sd)[i].second))
        << (*sd)[i].first;
    ++i;
  }
}

TEST_F(PublishedFilesTest, LegacyTruncationsFail) {
  std::string bytes;
  Load("model_199.pt", &bytes);
  if (IsSkipped()) return;
  const absl::string_view all(bytes);
  for (size_t n = 0; n < 2000; ++n) {
    EXPECT_FALSE(ParseTorchStateDict(all.substr(0, n)).ok()) << n;
  }
  for (size_t n = 2000; n < bytes.size(); n += 997) {
    EXPECT_FALSE(ParseTorchStateDict(all.substr(0, n)).ok()) << n;
  }
  EXPECT_FALSE(ParseTorchStateDict(all.substr(0, bytes.size() - 1)).ok());
}

TEST_F(PublishedFilesTest, ZipTruncationsFail) {
  std::string bytes;
  Load("golden-decode-seed1234.pt", &bytes);
  if (IsSkipped()) return;
  const absl::string_view all(bytes);
  for (size_t n = 0; n < bytes.size(); n += 9973) {
    EXPECT_FALSE(ParseTorchStateDict(all.substr(0, n)).ok()) << n;
  }
}

TEST_F(PublishedFilesTest, LegacyFlippedBytesNeverCrash) {
  std::string bytes;
  Load("model_199.pt", &bytes);
  if (IsSkipped()) return;
  // Where the pickles end and the raw storages begin.
  const size_t pickles_end = 36623;
  int failures = 0, successes = 0;
  auto try_flip = [&](size_t pos, unsigned char mask) {
    const char saved = bytes[pos];
    bytes[pos] = static_cast<char>(saved ^ mask);
    absl::StatusOr<StateDict> sd = ParseTorchStateDict(bytes);
    bytes[pos] = saved;
    if (sd.ok()) {
      ++successes;
      EXPECT_LE(sd->size(), 220u);
    } else {
      ++failures;
      EXPECT_NE(sd.status().code(), absl::StatusCode::kInternal)
          << pos << ": " << sd.status();
    }
  };
  for (size_t pos = 0; pos < pickles_end; pos += 11) {
    try_flip(pos, 0xff);
    try_flip(pos, static_cast<unsigned char>(1u << (pos % 8)));
  }
  // Pseudo-random positions anywhere, storages' element counts included.
  uint64_t state = 1234;
  for (int i = 0; i < 600; ++i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    try_flip((state >> 17) % bytes.size(),
             static_cast<unsigned char>(1 + (state >> 7) % 255));
  }
  EXPECT_GT(failures, 0);
  EXPECT_GT(successes, 0);
  // The buffer is intact again.
  EXPECT_TRUE(ParseTorchStateDict(bytes).ok());
}

}  // namespace
}  // namespace mugl
