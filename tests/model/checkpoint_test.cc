// Tests of the native checkpoint: SHA-256, the manifest and the file format,
// including hostile files (truncated, corrupted, crafted).
#include "model/checkpoint.h"

#include <sys/stat.h>
#include <torch/types.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <new>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "motion/manifest.h"
#include "motion/sha256.h"

// Records the largest single operator-new request while enabled, so tests can
// check that hostile files cause no large allocation. Not under sanitizers,
// which provide their own operator new.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define MUGL_TRACK_ALLOCATIONS 0
#else
#define MUGL_TRACK_ALLOCATIONS 1
#endif

namespace {
std::atomic<bool> g_track_allocations{false};
std::atomic<size_t> g_largest_allocation{0};
}  // namespace

#if MUGL_TRACK_ALLOCATIONS
void* operator new(size_t n) {
  if (g_track_allocations.load(std::memory_order_relaxed)) {
    size_t seen = g_largest_allocation.load(std::memory_order_relaxed);
    while (n > seen && !g_largest_allocation.compare_exchange_weak(seen, n)) {
    }
  }
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
#endif

namespace mugl {
namespace {

using ::testing::HasSubstr;

// --- helpers ---------------------------------------------------------------

const std::vector<int> kParents = {-1, 0,  0,  0,  1,  2,  3,  4,
                                   5,  6,  7,  8,  9,  9,  9,  12,
                                   13, 14, 16, 17, 18, 19, 15, 15};

Manifest TestManifest() {
  Manifest m;
  m.model_version = "mugl-test-1";
  for (int i = 0; i < 120; ++i) {
    m.class_names.push_back(absl::StrCat("class_", i));
    const bool two =
        i == 19 || (i >= 49 && i <= 55) || (i >= 57 && i <= 59) || i >= 105;
    m.class_num_people.push_back(two ? 2 : 1);
    m.class_ntu_action.push_back(i + 1);
  }
  for (int i = 0; i < 24 * 3; ++i) m.rest_pose.push_back(0.01f * i - 0.3f);
  m.parents = kParents;
  for (int c = 0; c < 3; ++c) {
    const float v[6] = {1.0f, 0.0f, 0.0f, 1.0f, 0.1f * c, -0.2f};
    m.viewpoints.insert(m.viewpoints.end(), v, v + 6);
  }
  m.provenance.kind = "random";
  m.provenance.source_file = "none";
  m.provenance.source_sha256 = std::string(64, 'a');
  m.provenance.details = {{"seed", 1234},
                          {"flags", {{"lr", 0.015}, {"batch", 100}}},
                          {"note", "caf\xc3\xa9"}};
  m.provenance.created_utc = "2024-05-01T12:00:00Z";
  return m;
}

// A few tensors of every kind the format must carry.
Checkpoint SmallCheckpoint() {
  Checkpoint c;
  c.manifest = TestManifest();
  c.weights.emplace_back("layer1.w",
                         torch::arange(12, torch::kFloat32).reshape({3, 4}));
  c.weights.emplace_back("layer2.w", torch::full({5}, 0.5f));
  c.weights.emplace_back("bn.num_batches_tracked",
                         torch::scalar_tensor(int64_t{42}, torch::kInt64));
  c.weights.emplace_back("empty", torch::empty({0, 5}, torch::kFloat32));
  c.weights.emplace_back(
      "ids", torch::tensor({std::numeric_limits<int64_t>::min(), int64_t{-1},
                            std::numeric_limits<int64_t>::max()}));
  // Special floats, and a non-contiguous input.
  torch::Tensor special =
      torch::tensor({-0.0f, std::numeric_limits<float>::quiet_NaN(),
                     std::numeric_limits<float>::infinity(),
                     std::numeric_limits<float>::denorm_min()});
  c.weights.emplace_back("special", special);
  c.weights.emplace_back("transposed",
                         torch::arange(6, torch::kFloat32).reshape({2, 3}).t());
  return c;
}

bool BitIdentical(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.scalar_type() != b.scalar_type() || a.sizes() != b.sizes()) {
    return false;
  }
  const torch::Tensor ca = a.contiguous();
  const torch::Tensor cb = b.contiguous();
  const size_t n = ca.numel() * ca.element_size();
  return n == 0 || std::memcmp(ca.data_ptr(), cb.data_ptr(), n) == 0;
}

uint64_t Load(const std::string& b, size_t pos, int n) {
  uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) {
    v = (v << 8) | static_cast<unsigned char>(b[pos + i]);
  }
  return v;
}

void Store(std::string* b, size_t pos, int n, uint64_t v) {
  for (int i = 0; i < n; ++i) (*b)[pos + i] = static_cast<char>(v >> (8 * i));
}

// Recomputes the trailer after a deliberate corruption.
void Reseal(std::string* b) {
  const std::string body = b->substr(0, b->size() - 32);
  Sha256Hasher h;
  h.Update(body);
  const auto digest = h.FinishRaw();
  b->replace(b->size() - 32, 32, reinterpret_cast<const char*>(digest.data()),
             32);
}

// Byte positions of one tensor-table entry's fields.
struct EntryPos {
  size_t name_len, name, dtype, rank, dims, data_offset, data_len;
};

size_t TensorCountPos(const std::string& b) { return 24 + Load(b, 16, 8); }

std::vector<EntryPos> LocateEntries(const std::string& b) {
  size_t pos = TensorCountPos(b);
  const uint64_t count = Load(b, pos, 8);
  pos += 8;
  std::vector<EntryPos> out;
  for (uint64_t i = 0; i < count; ++i) {
    EntryPos e;
    e.name_len = pos;
    e.name = pos + 4;
    e.dtype = e.name + Load(b, pos, 4);
    e.rank = e.dtype + 1;
    e.dims = e.rank + 1;
    e.data_offset = e.dims + 8 * static_cast<unsigned char>(b[e.rank]);
    e.data_len = e.data_offset + 8;
    pos = e.data_len + 8;
    out.push_back(e);
  }
  return out;
}

// Puts `text` in place of the manifest (padded with JSON whitespace to the
// same length, so nothing else moves) and reseals.
std::string WithManifestText(std::string b, const std::string& text) {
  const size_t len = Load(b, 16, 8);
  EXPECT_LE(text.size(), len);
  std::string padded = text;
  padded.resize(len, ' ');
  b.replace(24, len, padded);
  Reseal(&b);
  return b;
}

std::string TempPath(const std::string& name) {
  return absl::StrCat(testing::TempDir(), "/mugl_checkpoint_test_", getpid(),
                      "_", name);
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Parses `bytes` and returns the status, checking that no allocation larger
// than 1 MiB was made on the way (the small checkpoint is a few KiB).
absl::Status ParseStatusWithoutLargeAllocation(const std::string& bytes) {
  g_largest_allocation = 0;
  g_track_allocations = true;
  absl::Status status = ParseCheckpoint(bytes).status();
  g_track_allocations = false;
  if (MUGL_TRACK_ALLOCATIONS) {
    EXPECT_LT(g_largest_allocation.load(), size_t{1} << 20);
  }
  return status;
}

// --- SHA-256 ---------------------------------------------------------------

TEST(Sha256Test, KnownVectors) {
  EXPECT_EQ(Sha256Hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256Test, IncrementalMatchesOneShotAndResets) {
  const std::string text(100000, 'x');
  Sha256Hasher h;
  h.Update(absl::string_view(text).substr(0, 7));
  h.Update(absl::string_view(text).substr(7));
  EXPECT_EQ(h.FinishHex(), Sha256Hex(text));
  h.Update("abc");
  const auto raw = h.FinishRaw();
  EXPECT_EQ(BytesToHex(absl::string_view(
                reinterpret_cast<const char*>(raw.data()), raw.size())),
            Sha256Hex("abc"));
}

TEST(Sha256Test, File) {
  const std::string path = TempPath("sha");
  const std::string text(200000, 'q');
  std::ofstream(path, std::ios::binary) << text;
  absl::StatusOr<std::string> hex = Sha256FileHex(path);
  ASSERT_TRUE(hex.ok()) << hex.status();
  EXPECT_EQ(*hex, Sha256Hex(text));
  std::remove(path.c_str());
  EXPECT_EQ(Sha256FileHex(path).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(Sha256FileHex(testing::TempDir()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(Sha256Test, PublishedWeightsMatchSha256Sums) {
  const std::string dir = MUGL_SHARED_DIR;
  struct stat st;
  if (::stat((dir + "/model_199.pt").c_str(), &st) != 0) {
    GTEST_SKIP() << "published weights not found in " << dir;
  }
  absl::StatusOr<std::string> hex = Sha256FileHex(dir + "/model_199.pt");
  ASSERT_TRUE(hex.ok()) << hex.status();
  EXPECT_THAT(ReadAll(dir + "/SHA256SUMS"),
              HasSubstr(absl::StrCat(*hex, "  model_199.pt")));
}

// --- manifest --------------------------------------------------------------

TEST(ManifestTest, TestManifestIsValid) {
  const Manifest m = TestManifest();
  EXPECT_TRUE(ValidateManifest(m).ok()) << ValidateManifest(m);
  EXPECT_EQ(m.num_viewpoints(), 3);
}

TEST(ManifestTest, JsonRoundTripIsExact) {
  const Manifest m = TestManifest();
  const nlohmann::json j = ManifestToJson(m);
  absl::StatusOr<Manifest> back = ParseManifestJson(j.dump());
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(ManifestToJson(*back), j);
  EXPECT_EQ(back->rest_pose, m.rest_pose);  // bit-exact floats
  EXPECT_EQ(back->viewpoints, m.viewpoints);
  EXPECT_EQ(back->length_threshold, m.length_threshold);
  EXPECT_EQ(back->fps, m.fps);
  EXPECT_EQ(back->parents, kParents);
  EXPECT_EQ(back->provenance.details["flags"]["batch"], 100);
}

absl::Status ValidateWith(void (*mutate)(Manifest&)) {
  Manifest m = TestManifest();
  mutate(m);
  return ValidateManifest(m);
}

void ExpectFieldError(const absl::Status& s, const std::string& field) {
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(std::string(s.message()), HasSubstr(field));
}

TEST(ManifestTest, ValidationErrorsNameTheField) {
  ExpectFieldError(ValidateWith([](Manifest& m) { m.parents[3] = 5; }),
                   "parents[3]");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.parents[0] = 0; }),
                   "parents[0]");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.parents.pop_back(); }),
                   "parents");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.class_names.pop_back(); }),
                   "class_names");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.class_names[7] = ""; }),
                   "class_names[7]");
  ExpectFieldError(
      ValidateWith([](Manifest& m) { m.class_names[8] = "bad\xff"; }),
      "class_names[8]");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.class_num_people[5] = 3; }),
                   "class_num_people[5]");
  ExpectFieldError(
      ValidateWith([](Manifest& m) { m.class_ntu_action.resize(3); }),
      "class_ntu_action");
  EXPECT_TRUE(
      ValidateWith([](Manifest& m) { m.class_ntu_action.clear(); }).ok());
  ExpectFieldError(ValidateWith([](Manifest& m) { m.rest_pose.pop_back(); }),
                   "rest_pose");
  ExpectFieldError(
      ValidateWith([](Manifest& m) { m.rest_pose[4] = std::nanf(""); }),
      "rest_pose[4]");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.viewpoints.push_back(1); }),
                   "viewpoints");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.viewpoints.clear(); }),
                   "viewpoints");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.length_threshold = 1.0f; }),
                   "length_threshold");
  ExpectFieldError(
      ValidateWith([](Manifest& m) { m.length_threshold = std::nanf(""); }),
      "length_threshold");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.fps = 0; }), "fps");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.model_version = ""; }),
                   "model_version");
  ExpectFieldError(ValidateWith([](Manifest& m) {
                     m.model_version = std::string(129, 'v');
                   }),
                   "model_version");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.model_version = "a\nb"; }),
                   "model_version");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.sizes.num_joints = 0; }),
                   "sizes.num_joints");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.sizes.num_classes = 119; }),
                   "class_names");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.format_version = 2; }),
                   "format_version");
  ExpectFieldError(ValidateWith([](Manifest& m) { m.provenance.kind = "x"; }),
                   "provenance.kind");
  ExpectFieldError(
      ValidateWith([](Manifest& m) { m.provenance.source_sha256 = "ABC"; }),
      "provenance.source_sha256");
  ExpectFieldError(ValidateWith([](Manifest& m) {
                     m.provenance.details = nlohmann::json::array();
                   }),
                   "provenance.details");
}

TEST(ManifestTest, FromJsonNamesMissingKeys) {
  nlohmann::json j = ManifestToJson(TestManifest());
  j.erase("fps");
  j["sizes"].erase("num_joints");
  j["provenance"].erase("kind");
  absl::Status s = ManifestFromJson(j).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("fps"));
  EXPECT_THAT(std::string(s.message()), HasSubstr("sizes.num_joints"));
  EXPECT_THAT(std::string(s.message()), HasSubstr("provenance.kind"));
}

TEST(ManifestTest, FromJsonChecksTypesAndIgnoresUnknownKeys) {
  const nlohmann::json good = ManifestToJson(TestManifest());
  {
    nlohmann::json j = good;
    j["some_future_key"] = {1, 2, 3};
    j["provenance"]["another"] = "x";
    j.erase("class_ntu_action");
    EXPECT_TRUE(ManifestFromJson(j).ok()) << ManifestFromJson(j).status();
  }
  auto expect = [&](void (*mutate)(nlohmann::json&), const std::string& field) {
    nlohmann::json j = good;
    mutate(j);
    ExpectFieldError(ManifestFromJson(j).status(), field);
  };
  expect([](nlohmann::json& j) { j["parents"][2] = 0.5; }, "parents[2]");
  expect([](nlohmann::json& j) { j["parents"][2] = true; }, "parents[2]");
  expect([](nlohmann::json& j) { j["fps"] = "7.5"; }, "fps");
  expect([](nlohmann::json& j) { j["fps"] = 1e300; }, "fps");
  expect([](nlohmann::json& j) { j["sizes"]["num_people"] = 1e10; },
         "sizes.num_people");
  expect([](nlohmann::json& j) { j["sizes"]["num_people"] = 5000000000; },
         "sizes.num_people");
  expect([](nlohmann::json& j) { j["class_names"][0] = 3; }, "class_names[0]");
  expect([](nlohmann::json& j) { j["rest_pose"] = "none"; }, "rest_pose");
  expect([](nlohmann::json& j) { j["sizes"] = 3; }, "sizes");
  expect([](nlohmann::json& j) { j["provenance"]["details"] = 3; },
         "provenance.details");
  expect([](nlohmann::json& j) { j["format_version"] = 2; }, "format_version");
  EXPECT_EQ(ManifestFromJson(nlohmann::json::array()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(ManifestTest, ParseRefusesMalformedAndDeepJson) {
  EXPECT_EQ(ParseManifestJson("{").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseManifestJson("").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseManifestJson("{} x").status().code(),
            absl::StatusCode::kInvalidArgument);
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  absl::Status s = ParseManifestJson(deep).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("nested"));
  // Brackets inside strings do not count.
  nlohmann::json j = ManifestToJson(TestManifest());
  j["provenance"]["details"]["text"] = std::string(1000, '[');
  EXPECT_TRUE(ParseManifestJson(j.dump()).ok());
}

// --- checkpoint ------------------------------------------------------------

TEST(CheckpointTest, RoundTrip) {
  const Checkpoint c = SmallCheckpoint();
  ASSERT_TRUE(ValidateCheckpoint(c).ok()) << ValidateCheckpoint(c);
  const std::string bytes = SerializeCheckpoint(c);
  ASSERT_FALSE(bytes.empty());
  EXPECT_EQ(bytes.substr(0, 8), "MUGLCKPT");
  absl::StatusOr<Checkpoint> back = ParseCheckpoint(bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(ManifestToJson(back->manifest).dump(),
            ManifestToJson(c.manifest).dump());
  ASSERT_EQ(back->weights.size(), c.weights.size());
  for (size_t i = 0; i < c.weights.size(); ++i) {
    const auto& [name, t] = back->weights[i];
    SCOPED_TRACE(name);
    EXPECT_EQ(name, c.weights[i].first);
    EXPECT_TRUE(BitIdentical(t, c.weights[i].second));
    EXPECT_TRUE(t.is_contiguous());
    EXPECT_TRUE(t.device().is_cpu());
    // Owns its memory: not a view into `bytes`.
    const char* p = static_cast<const char*>(t.data_ptr());
    if (t.numel() > 0) {
      EXPECT_TRUE(p < bytes.data() || p >= bytes.data() + bytes.size());
    }
  }
  EXPECT_EQ(back->weights[2].second.dim(), 0);
  EXPECT_EQ(back->weights[2].second.item<int64_t>(), 42);
  EXPECT_EQ(back->weights[3].second.numel(), 0);
  EXPECT_EQ(back->weights[3].second.sizes(), torch::IntArrayRef({0, 5}));
}

TEST(CheckpointTest, SerializationIsDeterministicAndAligned) {
  const Checkpoint c = SmallCheckpoint();
  const std::string a = SerializeCheckpoint(c);
  EXPECT_EQ(a, SerializeCheckpoint(c));
  const std::string sum = ContentChecksum(c);
  EXPECT_EQ(sum.size(), 64u);
  EXPECT_EQ(sum, ContentChecksum(SmallCheckpoint()));
  EXPECT_EQ(sum, BytesToHex(absl::string_view(a).substr(a.size() - 32)));
  EXPECT_EQ(sum, Sha256Hex(absl::string_view(a).substr(0, a.size() - 32)));
  // Changing one weight changes the checksum.
  Checkpoint d = SmallCheckpoint();
  d.weights[1].second[2] = 0.25f;
  EXPECT_NE(ContentChecksum(d), sum);
  // Every tensor's data is 64-aligned in the file.
  const std::vector<EntryPos> entries = LocateEntries(a);
  const size_t table_end = entries.back().data_len + 8;
  const size_t data_start = (table_end + 63) / 64 * 64;
  for (const EntryPos& e : entries) {
    EXPECT_EQ((data_start + Load(a, e.data_offset, 8)) % 64, 0u);
  }
}

TEST(CheckpointTest, WriteAndReadFile) {
  const std::string path = TempPath("rw.ckpt");
  const Checkpoint c = SmallCheckpoint();
  ASSERT_TRUE(WriteCheckpoint(path, c).ok());
  struct stat st;
  EXPECT_NE(::stat((path + ".tmp").c_str(), &st), 0);  // renamed away
  EXPECT_EQ(ReadAll(path), SerializeCheckpoint(c));
  absl::StatusOr<Checkpoint> back = ReadCheckpoint(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(ManifestToJson(back->manifest), ManifestToJson(c.manifest));
  for (size_t i = 0; i < c.weights.size(); ++i) {
    EXPECT_TRUE(BitIdentical(back->weights[i].second, c.weights[i].second));
  }

  absl::StatusOr<CheckpointSummary> summary = InspectCheckpoint(path);
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(summary->content_sha256, ContentChecksum(c));
  EXPECT_EQ(summary->file_sha256, *Sha256FileHex(path));
  EXPECT_EQ(summary->num_parameters, 12u + 5 + 1 + 0 + 3 + 4 + 6);
  EXPECT_EQ(summary->num_tensors, c.weights.size());
  EXPECT_EQ(summary->manifest.model_version, "mugl-test-1");

  // Overwriting an existing checkpoint works.
  Checkpoint c2 = SmallCheckpoint();
  c2.manifest.model_version = "mugl-test-2";
  ASSERT_TRUE(WriteCheckpoint(path, c2).ok());
  EXPECT_EQ(ReadCheckpoint(path)->manifest.model_version, "mugl-test-2");
  std::remove(path.c_str());
}

TEST(CheckpointTest, FileErrors) {
  const std::string path = TempPath("missing.ckpt");
  EXPECT_EQ(ReadCheckpoint(path).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(InspectCheckpoint(path).status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(ReadCheckpoint(testing::TempDir()).status().code(),
            absl::StatusCode::kInvalidArgument);

  const std::string big = TempPath("big.ckpt");
  ASSERT_TRUE(WriteCheckpoint(big, SmallCheckpoint()).ok());
  const uint64_t size = ReadAll(big).size();
  CheckpointLimits limits;
  limits.max_file_bytes = size - 1;
  absl::Status s = ReadCheckpoint(big, limits).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("limit"));
  limits.max_file_bytes = size;
  EXPECT_TRUE(ReadCheckpoint(big, limits).ok());
  std::remove(big.c_str());

  // A FIFO is refused at once, not waited on.
  const std::string fifo = TempPath("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(ReadCheckpoint(fifo).status().code(),
            absl::StatusCode::kInvalidArgument);
  std::remove(fifo.c_str());
}

TEST(CheckpointTest, InvalidCheckpointsAreNotWritten) {
  const std::string path = TempPath("invalid.ckpt");
  auto expect_refused = [&](const Checkpoint& c) {
    EXPECT_EQ(ValidateCheckpoint(c).code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(SerializeCheckpoint(c), "");
    EXPECT_EQ(ContentChecksum(c), "");
    EXPECT_EQ(WriteCheckpoint(path, c).code(),
              absl::StatusCode::kInvalidArgument);
    struct stat st;
    EXPECT_NE(::stat(path.c_str(), &st), 0);
    EXPECT_NE(::stat((path + ".tmp").c_str(), &st), 0);
  };
  Checkpoint c = SmallCheckpoint();
  c.weights.emplace_back("int32", torch::zeros({2}, torch::kInt32));
  expect_refused(c);
  c = SmallCheckpoint();
  c.weights.emplace_back("layer1.w", torch::zeros({2}));
  expect_refused(c);
  c = SmallCheckpoint();
  c.weights.emplace_back("", torch::zeros({2}));
  expect_refused(c);
  c = SmallCheckpoint();
  c.weights.emplace_back("undefined", torch::Tensor());
  expect_refused(c);
  c = SmallCheckpoint();
  c.weights.emplace_back("rank9", torch::zeros({1, 1, 1, 1, 1, 1, 1, 1, 1}));
  expect_refused(c);
  c = SmallCheckpoint();
  c.manifest.parents[3] = 7;
  expect_refused(c);
  EXPECT_EQ(
      WriteCheckpoint("/nonexistent-dir/x.ckpt", SmallCheckpoint()).code(),
      absl::StatusCode::kNotFound);
}

TEST(CheckpointTest, EveryTruncationIsDataLoss) {
  const std::string bytes = SerializeCheckpoint(SmallCheckpoint());
  ASSERT_LT(bytes.size(), 16384u);
  for (size_t n = 0; n < bytes.size(); ++n) {
    absl::Status s =
        ParseCheckpoint(absl::string_view(bytes).substr(0, n)).status();
    ASSERT_EQ(s.code(), absl::StatusCode::kDataLoss) << "length " << n << s;
  }
  // Trailing garbage is refused too.
  EXPECT_EQ(ParseCheckpoint(bytes + "x").status().code(),
            absl::StatusCode::kDataLoss);
}

TEST(CheckpointTest, EverySingleByteFlipIsRefused) {
  const std::string bytes = SerializeCheckpoint(SmallCheckpoint());
  for (size_t i = 0; i < bytes.size(); ++i) {
    for (unsigned char mask : {0x01, 0x80, 0xff}) {
      std::string corrupt = bytes;
      corrupt[i] = static_cast<char>(corrupt[i] ^ mask);
      absl::Status s = ParseCheckpoint(corrupt).status();
      ASSERT_FALSE(s.ok()) << "offset " << i;
      if (i >= 12) {  // past the magic and the version
        ASSERT_EQ(s.code(), absl::StatusCode::kDataLoss) << "offset " << i;
        ASSERT_THAT(std::string(s.message()), HasSubstr("checksum mismatch"));
      }
    }
  }
}

TEST(CheckpointTest, HeaderErrors) {
  const std::string good = SerializeCheckpoint(SmallCheckpoint());
  std::string b = good;
  b[0] = 'X';
  EXPECT_EQ(ParseCheckpoint(b).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseCheckpoint("PK\x03\x04 not ours at all").status().code(),
            absl::StatusCode::kInvalidArgument);

  b = good;
  Store(&b, 8, 4, 2);
  Reseal(&b);
  absl::Status s = ParseCheckpoint(b).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(s.message(), "checkpoint format version 2, this build reads 1");

  b = good;
  Store(&b, 12, 4, 1);
  Reseal(&b);
  EXPECT_EQ(ParseCheckpoint(b).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

// Each crafted corruption carries a valid trailer, so only the structural
// checks can refuse it.
TEST(CheckpointTest, StructuralCorruptionsAreRefused) {
  const std::string good = SerializeCheckpoint(SmallCheckpoint());
  ASSERT_TRUE(ParseStatusWithoutLargeAllocation(good).ok());
  if (MUGL_TRACK_ALLOCATIONS) {
    EXPECT_GT(g_largest_allocation.load(), 0u);  // the tracking works
  }
  const std::vector<EntryPos> e = LocateEntries(good);
  ASSERT_EQ(e.size(), 7u);
  const size_t count_pos = TensorCountPos(good);

  struct Case {
    std::string what;
    std::function<void(std::string*)> corrupt;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"huge tensor_count",
       [&](std::string* b) { Store(b, count_pos, 8, uint64_t{1} << 62); },
       "tensor_count"},
      {"tensor_count within limit but past the end",
       [&](std::string* b) { Store(b, count_pos, 8, 4000); }, "tensor_count"},
      {"tensor_count one more",
       [&](std::string* b) { Store(b, count_pos, 8, 8); }, ""},
      {"huge manifest_len",
       [&](std::string* b) { Store(b, 16, 8, uint64_t{1} << 62); },
       "manifest_len"},
      {"manifest_len within limit but past the end",
       [&](std::string* b) { Store(b, 16, 8, 1 << 20); }, "manifest_len"},
      {"manifest_len shorter",
       [&](std::string* b) { Store(b, 16, 8, Load(*b, 16, 8) - 1); }, ""},
      {"huge name_len",
       [&](std::string* b) { Store(b, e[0].name_len, 4, 0xffffffffu); },
       "name_len"},
      {"empty name", [&](std::string* b) { Store(b, e[0].name_len, 4, 0); },
       ""},
      {"duplicate names",
       [&](std::string* b) {
         (*b)[e[1].name + 5] = '1';  // "layer2.w" -> "layer1.w"
       },
       "duplicate"},
      {"control character in name",
       [&](std::string* b) { (*b)[e[1].name + 5] = '\n'; }, "name"},
      {"bad dtype", [&](std::string* b) { (*b)[e[0].dtype] = 7; }, "dtype"},
      {"dtype changes the size", [&](std::string* b) { (*b)[e[0].dtype] = 1; },
       "data_len"},
      {"rank 200",
       [&](std::string* b) { (*b)[e[0].rank] = static_cast<char>(200); },
       "rank"},
      {"negative dim",
       [&](std::string* b) {
         Store(b, e[0].dims, 8, static_cast<uint64_t>(int64_t{-3}));
       },
       "negative"},
      {"dims overflow",
       [&](std::string* b) {
         Store(b, e[0].dims, 8, uint64_t{1} << 40);
         Store(b, e[0].dims + 8, 8, uint64_t{1} << 40);
       },
       "overflow"},
      {"dims overflow with itemsize",
       [&](std::string* b) {
         Store(b, e[0].dims, 8, uint64_t{1} << 62);  // times 4 bytes
         Store(b, e[0].dims + 8, 8, 1);
       },
       "overflow"},
      {"huge dims with matching data_len",
       [&](std::string* b) {
         Store(b, e[0].dims, 8, uint64_t{1} << 40);
         Store(b, e[0].dims + 8, 8, 1);
         Store(b, e[0].data_len, 8, uint64_t{4} << 40);
       },
       "runs past"},
      {"dims disagree with data_len",
       [&](std::string* b) { Store(b, e[0].dims, 8, 4); }, "data_len"},
      {"huge data_offset",
       [&](std::string* b) {
         Store(b, e[0].data_offset, 8, uint64_t{0xffffffffffffffc0});
       },
       "runs past"},
      {"misaligned data_offset",
       [&](std::string* b) {
         Store(b, e[1].data_offset, 8, Load(*b, e[1].data_offset, 8) + 4);
       },
       "multiple of 64"},
      {"overlapping data",
       [&](std::string* b) {
         Store(b, e[1].data_offset, 8, Load(*b, e[0].data_offset, 8));
       },
       "overlap"},
      {"non-zero padding",
       [&](std::string* b) {
         const size_t table_end = e.back().data_len + 8;
         ASSERT_NE(table_end % 64, 0u);
         (*b)[table_end] = 1;
       },
       "padding"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    std::string b = good;
    c.corrupt(&b);
    Reseal(&b);
    absl::Status s = ParseStatusWithoutLargeAllocation(b);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_THAT(std::string(s.message()), HasSubstr(c.message));
  }

  // Stricter limits are honoured.
  CheckpointLimits limits;
  limits.max_tensors = 6;
  EXPECT_EQ(ParseCheckpoint(good, limits).status().code(),
            absl::StatusCode::kInvalidArgument);
  limits = CheckpointLimits();
  limits.max_rank = 1;
  EXPECT_EQ(ParseCheckpoint(good, limits).status().code(),
            absl::StatusCode::kInvalidArgument);
  limits = CheckpointLimits();
  limits.max_name_bytes = 8;
  EXPECT_EQ(ParseCheckpoint(good, limits).status().code(),
            absl::StatusCode::kInvalidArgument);
  limits = CheckpointLimits();
  limits.max_manifest_bytes = 100;
  EXPECT_EQ(ParseCheckpoint(good, limits).status().code(),
            absl::StatusCode::kInvalidArgument);
  limits = CheckpointLimits();
  limits.max_file_bytes = 100;
  EXPECT_EQ(ParseCheckpoint(good, limits).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// Random corruptions of the header and tensor table, resealed: whatever
// happens, no crash, no large allocation, and a result that is either an
// error or a checkpoint that can be serialized and read again.
TEST(CheckpointTest, RandomResealedCorruptionsAreHandled) {
  const std::string good = SerializeCheckpoint(SmallCheckpoint());
  const std::vector<EntryPos> e = LocateEntries(good);
  const size_t table_end = e.back().data_len + 8;
  const size_t manifest_end = TensorCountPos(good);
  std::mt19937_64 rng(20240501);
  int accepted = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    std::string b = good;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) {
      // Mostly the binary header and table, where structure lives.
      const size_t pos = rng() % 4 != 0
                             ? manifest_end + rng() % (table_end - manifest_end)
                             : 16 + rng() % (table_end - 16);
      b[pos] = static_cast<char>(rng());
    }
    Reseal(&b);
    g_largest_allocation = 0;
    g_track_allocations = true;
    absl::StatusOr<Checkpoint> c = ParseCheckpoint(b);
    g_track_allocations = false;
    if (MUGL_TRACK_ALLOCATIONS) {
      ASSERT_LT(g_largest_allocation.load(), size_t{1} << 20) << iter;
    }
    if (c.ok()) {
      ++accepted;
      EXPECT_EQ(ParseCheckpoint(SerializeCheckpoint(*c)).ok(), true);
    }
  }
  EXPECT_LT(accepted, 3000);
}

TEST(CheckpointTest, CorruptManifestsAreRefused) {
  const std::string good = SerializeCheckpoint(SmallCheckpoint());
  auto status_with = [&](const std::string& text) {
    return ParseStatusWithoutLargeAllocation(WithManifestText(good, text));
  };
  ExpectFieldError(status_with("{not json"), "manifest");
  ExpectFieldError(status_with("[1, 2]"), "manifest");
  ExpectFieldError(status_with(std::string(500, '[') + std::string(500, ']')),
                   "nested");
  nlohmann::json j = ManifestToJson(TestManifest());
  j["parents"][3] = 5;
  ExpectFieldError(status_with(j.dump()), "parents[3]");
  j = ManifestToJson(TestManifest());
  j["class_names"].erase(j["class_names"].size() - 1);
  ExpectFieldError(status_with(j.dump()), "class_names");
  j = ManifestToJson(TestManifest());
  j.erase("viewpoints");
  ExpectFieldError(status_with(j.dump()), "viewpoints");
  // Padding with whitespace alone keeps it valid.
  EXPECT_TRUE(status_with(ManifestToJson(TestManifest()).dump()).ok());
}

}  // namespace
}  // namespace mugl
