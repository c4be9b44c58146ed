// The HDF5 data files: round trip, the checks on open (each naming the
// dataset and sample), and mugl-sample's distillation (split, contents).
#include "train/dataset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "train/dataset_distill.h"

namespace mugl {
namespace {

using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/dataset_test_" + std::to_string(getpid()) +
         "_" + name;
}

const Generator& TestGenerator() {
  static const Generator* generator = [] {
    Checkpoint c = *MakeRandomCheckpoint(SyntheticManifest("test"), 7);
    GeneratorOptions options;
    options.num_threads = 1;
    return Generator::Create(c, options)->release();
  }();
  return *generator;
}

DistilledData Distil(double held_out, int per_class = 5) {
  DistillOptions o;
  o.per_class = per_class;
  o.seed = 3;
  o.held_out_fraction = held_out;
  o.classes = {0, 19, 56};
  return *DistillDataset(TestGenerator(), o);
}

// Writes a file with raw HDF5 calls: `data` as written by
// WriteMotionDataset, then dataset `name` replaced by `values` of `dims`.
void WriteRaw(const std::string& path, const MotionDataset& data,
              const std::string& replace, const std::vector<hsize_t>& dims,
              const std::vector<float>& values) {
  ASSERT_TRUE(WriteMotionDataset(path, data).ok());
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  H5Ldelete(file, replace.c_str(), H5P_DEFAULT);
  hid_t space = H5Screate_simple(dims.size(), dims.data(), nullptr);
  hid_t set = H5Dcreate2(file, replace.c_str(), H5T_IEEE_F32LE, space,
                         H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  H5Dclose(set);
  H5Sclose(space);
  H5Fclose(file);
}

TEST(DatasetTest, RoundTrip) {
  MotionDataset d = Distil(0.0).train;
  ASSERT_EQ(d.size, 15);
  const std::string path = TempPath("round.h5");
  ASSERT_TRUE(WriteMotionDataset(path, d).ok());
  absl::StatusOr<MotionDataset> back = ReadMotionDataset(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->size, d.size);
  EXPECT_EQ(back->rot6d, d.rot6d);
  EXPECT_EQ(back->mask, d.mask);
  EXPECT_EQ(back->labels, d.labels);
  EXPECT_EQ(back->root, d.root);
  EXPECT_EQ(back->seq, d.seq);
  EXPECT_EQ(back->mean_pose, d.mean_pose);
  EXPECT_EQ(back->lengths, d.lengths);
  EXPECT_EQ(*PeekMotionDatasetSize(path), 15);
}

// The same data written twice, seconds apart, are the same bytes: no object
// times in the file, so a regenerated file resumes a run (its SHA-256).
TEST(DatasetTest, TheSameDataAreTheSameBytes) {
  MotionDataset d = Distil(0.0).train;
  const std::string a = TempPath("same_a.h5"), b = TempPath("same_b.h5");
  ASSERT_TRUE(WriteMotionDataset(a, d).ok());
  sleep(2);
  ASSERT_TRUE(WriteMotionDataset(b, d).ok());
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string x = bytes(a);
  EXPECT_GT(x.size(), 1000u);
  EXPECT_TRUE(x == bytes(b));
}

TEST(DatasetTest, RefusesMissingAndForeignFiles) {
  EXPECT_EQ(ReadMotionDataset(TempPath("absent.h5")).status().code(),
            absl::StatusCode::kNotFound);
  const std::string path = TempPath("text.h5");
  FILE* f = fopen(path.c_str(), "w");
  fputs("not hdf5", f);
  fclose(f);
  EXPECT_THAT(ReadMotionDataset(path).status().message(),
              HasSubstr("not an HDF5 file"));
}

TEST(DatasetTest, NamesTheDatasetOfAWrongShape) {
  MotionDataset d = Distil(0.0).train;
  const std::string path = TempPath("shape.h5");
  WriteRaw(path, d, "mask", {15, 64, 140},
           std::vector<float>(15 * 64 * 140, 1.0f));
  absl::Status s = ReadMotionDataset(path).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("dataset 'mask' has shape (15, 64, 140), "
                                     "expected (N, 64, 144)"));
  WriteRaw(path, d, "seq", {14, 64}, std::vector<float>(14 * 64, 1.0f));
  EXPECT_THAT(ReadMotionDataset(path).status().message(),
              HasSubstr("dataset 'seq' has 14 samples"));
}

TEST(DatasetTest, NamesTheSampleWithANaN) {
  MotionDataset d = Distil(0.0).train;
  std::vector<float> rot6d = d.rot6d;
  rot6d[(2 * 64 + 3) * 288 + 5] = std::nanf("");
  const std::string path = TempPath("nan.h5");
  WriteRaw(path, d, "rot6d", {15, 64, 288}, rot6d);
  EXPECT_THAT(ReadMotionDataset(path).status().message(),
              HasSubstr("dataset 'rot6d', sample 2: frame 3: NaN"));
  // In memory too: the writer refuses it.
  d.rot6d = rot6d;
  EXPECT_THAT(WriteMotionDataset(path, d).message(),
              HasSubstr("dataset 'rot6d', sample 2"));
}

TEST(DatasetTest, NamesTheSampleWithABadLengthOrLabel) {
  MotionDataset d = Distil(0.0).train;
  const std::string path = TempPath("length.h5");
  std::vector<float> mask = d.mask;
  std::fill(mask.begin() + 4 * 64 * 144, mask.begin() + 5 * 64 * 144, 0.0f);
  WriteRaw(path, d, "mask", {15, 64, 144}, mask);
  EXPECT_THAT(ReadMotionDataset(path).status().message(),
              HasSubstr("dataset 'mask', sample 4: person 1 has 0 valid "
                        "frames"));
  std::vector<float> y(15 * 120, 0.0f);
  for (int i = 0; i < 15; ++i) y[i * 120 + d.labels[i]] = 1.0f;
  y[7 * 120 + 9] = 1.0f;  // two ones
  WriteRaw(path, d, "y", {15, 120}, y);
  EXPECT_THAT(ReadMotionDataset(path).status().message(),
              HasSubstr("dataset 'y', sample 7: 2 ones"));
  std::vector<float> seq = d.seq;
  seq[6 * 64 + 1] = 1.5f;
  WriteRaw(path, d, "seq", {15, 64}, seq);
  EXPECT_THAT(ReadMotionDataset(path).status().message(),
              HasSubstr("dataset 'seq', sample 6: frame 1: value 1.5"));
}

// Writes the six datasets with `n` samples and no data (HDF5 reads unwritten
// elements as zeros), chunked (one sample a chunk) or contiguous; with
// `external`, rot6d's elements live in another file.
void WriteForged(const std::string& path, hsize_t n, bool chunked,
                 bool external = false) {
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const std::vector<std::pair<const char*, std::vector<hsize_t>>> sets = {
      {"rot6d", {n, 64, 288}}, {"mask", {n, 64, 144}}, {"y", {n, 120}},
      {"root", {n, 64, 2, 3}}, {"seq", {n, 64}},       {"mean_pose", {n, 144}}};
  for (const auto& [name, dims] : sets) {
    hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
    if (chunked) {
      std::vector<hsize_t> chunk = dims;
      chunk[0] = 1;
      H5Pset_chunk(plist, static_cast<int>(chunk.size()), chunk.data());
    }
    if (external && std::string(name) == "rot6d") {
      H5Pset_external(plist, (path + ".raw").c_str(), 0,
                      n * 64 * 288 * sizeof(float));
    }
    hid_t space = H5Screate_simple(dims.size(), dims.data(), nullptr);
    hid_t set = H5Dcreate2(file, name, H5T_IEEE_F32LE, space, H5P_DEFAULT,
                           plist, H5P_DEFAULT);
    EXPECT_GE(set, 0) << name;
    if (external && std::string(name) == "rot6d") {
      std::vector<float> zeros(n * 64 * 288, 0.0f);
      H5Dwrite(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT,
               zeros.data());
    }
    H5Dclose(set);
    H5Sclose(space);
    H5Pclose(plist);
  }
  H5Fclose(file);
}

// A file's shapes are checked against the data it holds before anything is
// allocated for them: a forged sample count used to overflow the element
// count (and std::vector threw) or allocate what the file never held.
TEST(DatasetTest, RefusesShapesTheFileDoesNotHold) {
  const std::string path = TempPath("forged.h5");
  WriteForged(path, hsize_t{1} << 53, /*chunked=*/true);
  absl::Status s = ReadMotionDataset(path).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("dataset 'rot6d' has shape "
                                     "(9007199254740992, 64, 288): too many "
                                     "elements"));
  EXPECT_EQ(*PeekMotionDatasetSize(path), int64_t{1} << 53);

  for (bool chunked : {false, true}) {
    WriteForged(path, 1000, chunked);
    s = ReadMotionDataset(path).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(s.message(),
                HasSubstr("dataset 'rot6d' has shape (1000, 64, 288) of "
                          "4-byte elements, but holds 0 bytes in the file"));
  }

  WriteForged(path, 2, /*chunked=*/false, /*external=*/true);
  EXPECT_THAT(ReadMotionDataset(path).status().message(),
              HasSubstr("dataset 'rot6d' is stored outside the file"));
  std::remove((path + ".raw").c_str());
}

TEST(DistillTest, SplitsEveryClassAndIsDeterministic) {
  DistilledData a = Distil(0.4, 10);
  DistilledData b = Distil(0.4, 10);
  EXPECT_EQ(a.train.size, 18);
  EXPECT_EQ(a.held_out.size, 12);
  EXPECT_EQ(a.train.rot6d, b.train.rot6d);
  EXPECT_EQ(a.held_out.rot6d, b.held_out.rot6d);
  std::map<int, int> held;
  for (int c : a.held_out.labels) ++held[c];
  EXPECT_EQ(held, (std::map<int, int>{{0, 4}, {19, 4}, {56, 4}}));
  // No motion is in both parts.
  std::set<float> first_values;
  for (int64_t i = 0; i < a.train.size; ++i) {
    first_values.insert(a.train.rot6d[i * 64 * 288 + 7]);
  }
  for (int64_t i = 0; i < a.held_out.size; ++i) {
    EXPECT_EQ(first_values.count(a.held_out.rot6d[i * 64 * 288 + 7]), 0u);
  }
}

TEST(DistillTest, SampleContents) {
  MotionDataset d = Distil(0.0).train;
  const Manifest& m = TestGenerator().manifest();
  for (int64_t i = 0; i < d.size; ++i) {
    const int length = d.lengths[i];
    const bool two = m.class_num_people[d.labels[i]] == 2;
    ASSERT_GE(length, 1);
    for (int t = 0; t < 64; ++t) {
      const float* mask = d.mask.data() + (i * 64 + t) * 144;
      EXPECT_EQ(mask[0], t < length ? 1.0f : 0.0f);
      EXPECT_EQ(mask[143], two && t < length ? 1.0f : 0.0f);
      const float s = d.seq[i * 64 + t];
      if (t >= length - 1) {
        EXPECT_EQ(s, 1.0f);
      } else {
        EXPECT_FLOAT_EQ(s, static_cast<float>(t) / (length - 1));
      }
    }
    for (int k = 0; k < 72; ++k) {
      EXPECT_EQ(d.mean_pose[i * 144 + k], m.rest_pose[k]);
      EXPECT_EQ(d.mean_pose[i * 144 + 72 + k], m.rest_pose[k]);
    }
  }
  // Person 2's root is person 1's plus the decoded displacement.
  float latent[352];
  TestGenerator().SampleLatent(3, 0, latent, nullptr);
  RawDecode raw = *TestGenerator().DecodeRaw(
      absl::MakeSpan(latent, 352), {0},
      absl::MakeSpan(const_cast<float*>(m.viewpoints.data()), 6));
  EXPECT_EQ(d.labels[0], 0);
  for (int a = 0; a < 3; ++a) {
    // (Batches of other sizes agree within 1e-5.)
    EXPECT_NEAR(d.root[a], raw.root[a], 1e-5);
    EXPECT_NEAR(d.root[3 + a], raw.root[a] + raw.root[3 + a], 1e-5);
  }
  EXPECT_EQ(d.lengths[0], raw.lengths[0]);
}

TEST(DistillTest, TargetCurves) {
  float curve[6];
  TargetSeqCurve(3, 6, SeqCurve::kOverLengthMinusOne, curve);
  EXPECT_THAT(curve,
              ::testing::ElementsAre(0.0f, 0.5f, 1.0f, 1.0f, 1.0f, 1.0f));
  TargetSeqCurve(4, 6, SeqCurve::kOverLength, curve);
  EXPECT_THAT(curve,
              ::testing::ElementsAre(0.0f, 0.25f, 0.5f, 0.75f, 1.0f, 1.0f));
  TargetSeqCurve(1, 6, SeqCurve::kOverLengthMinusOne, curve);
  EXPECT_EQ(curve[0], 0.0f);
  EXPECT_EQ(curve[1], 1.0f);
}

}  // namespace
}  // namespace mugl
