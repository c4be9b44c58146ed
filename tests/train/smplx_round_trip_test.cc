// THE ROUND TRIP: motions distilled from a checkpoint (mugl-sample
// --dataset's data), the same motions written as SMPL-X files (native 7.5
// fps and upsampled 30 fps), converted back by mugl-dataset's engine and by
// the tool itself: rotations (as matrices), roots, masks, lengths and the
// length curve match the distilled file; and a short training run on the
// converted data makes a checkpoint the generator loads and serves.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "motion/file_io.h"
#include "motion/rotation.h"
#include "tests/train/smplx_test_files.h"
#include "train/dataset.h"
#include "train/dataset_distill.h"
#include "train/smplx_dataset.h"
#include "train/smplx_manifest.h"
#include "train/trainer.h"

namespace mugl {
namespace {

using ::testing::HasSubstr;

constexpr int kPerClass = 4;
constexpr uint64_t kSeed = 5;
const std::vector<int> kClasses = {0, 19, 56};  // 19: two people

std::string Dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/smplx_round_trip_test_" +
                          std::to_string(getpid()) + "_" + name;
  EXPECT_TRUE(EnsureDirectory(dir).ok());
  return dir;
}

const Checkpoint& TeacherCheckpoint() {
  static const Checkpoint* c =
      new Checkpoint(*MakeRandomCheckpoint(SyntheticManifest("teacher"), 3));
  return *c;
}

const Generator& Teacher() {
  static const Generator* g = [] {
    GeneratorOptions options;
    options.num_threads = 1;
    return Generator::Create(TeacherCheckpoint(), options)->release();
  }();
  return *g;
}

const MotionDataset& Distilled() {
  static const MotionDataset* d = [] {
    DistillOptions o;
    o.per_class = kPerClass;
    o.seed = kSeed;
    o.classes = kClasses;
    return new MotionDataset(DistillDataset(Teacher(), o)->train);
  }();
  return *d;
}

// The distilled motions as Motions (sample s = motion c * K + i of the same
// seed), in the camera frame with rotations.
std::vector<Motion> Motions(bool upsample) {
  OutputOptions options;
  options.upsample = upsample;
  std::vector<Motion> all;
  for (int c : kClasses) {
    absl::StatusOr<std::vector<Motion>> m = Teacher().GenerateRequest(
        c, kSeed, kPerClass, 0, options, static_cast<int64_t>(c) * kPerClass);
    EXPECT_TRUE(m.ok()) << m.status();
    for (Motion& motion : *m) all.push_back(std::move(motion));
  }
  return all;
}

// Writes each motion's SMPL-X files into `dir` with the export contract's
// math (smplx_test_files.h) and returns the manifest text.
std::string WriteSmplxFiles(const std::vector<Motion>& motions,
                            const std::string& dir) {
  const Manifest& manifest = Teacher().manifest();
  std::string lines;
  for (const Motion& m : motions) {
    const int people = m.num_people;
    const std::string stem = "class" + std::to_string(m.class_id) + "_" +
                             std::to_string(m.index);
    std::array<double, 3> centre{};
    for (int a = 0; a < 3; ++a) {
      centre[a] = manifest.rest_pose[a] + m.trajectory[a];  // person 1, frame 0
    }
    std::string line = manifest.class_names[m.class_id];
    for (int p = 0; p < people; ++p) {
      smplx_test::CameraPerson person;
      person.frames = m.num_frames;
      person.rest.assign(manifest.rest_pose.begin(), manifest.rest_pose.end());
      for (int t = 0; t < m.num_frames; ++t) {
        for (int j = 0; j < 24; ++j) {
          float r9[9];
          QuaternionToRotmat(
              m.rotations.data() + ((static_cast<size_t>(t) * people + p) * 24 + j) * 4,
              r9);
          smplx_test::Mat3 r;
          for (int i = 0; i < 9; ++i) r[i] = r9[i];
          person.rotations.push_back(r);
        }
        const float* tr = m.trajectory.data() + (static_cast<size_t>(t) * people + p) * 3;
        person.root.push_back({manifest.rest_pose[0] + tr[0],
                               manifest.rest_pose[1] + tr[1],
                               manifest.rest_pose[2] + tr[2]});
      }
      smplx_test::FileOptions o;
      o.fps = m.fps;
      o.person = p + 1;
      o.camera_centre = centre;
      const std::string name =
          people == 1 ? stem + ".npz" : stem + "_p" + std::to_string(p + 1) + ".npz";
      EXPECT_TRUE(
          WriteFileAtomically(dir + "/" + name, smplx_test::SmplxFileBytes(person, o))
              .ok());
      line += "\t" + name;
    }
    lines += line + "\n";
  }
  return lines;
}

// The converted data against the distilled data, sample by sample.
void ExpectMatchesDistilled(const MotionDataset& got, double tol) {
  const MotionDataset& want = Distilled();
  ASSERT_EQ(got.size, want.size);
  const Manifest& manifest = Teacher().manifest();
  double worst_rot = 0, worst_root = 0;
  for (int64_t s = 0; s < want.size; ++s) {
    SCOPED_TRACE("sample " + std::to_string(s));
    EXPECT_EQ(got.labels[s], want.labels[s]);
    ASSERT_EQ(got.lengths[s], want.lengths[s]);
    const int people = manifest.class_num_people[want.labels[s]];
    for (int t = 0; t < 64; ++t) {
      for (int i = 0; i < 144; ++i) {
        ASSERT_EQ(got.mask[(s * 64 + t) * 144 + i], want.mask[(s * 64 + t) * 144 + i])
            << "frame " << t << " entry " << i;
      }
      EXPECT_FLOAT_EQ(got.seq[s * 64 + t], want.seq[s * 64 + t]);
      if (t >= want.lengths[s]) continue;  // rotations: valid frames only
      for (int p = 0; p < people; ++p) {
        for (int j = 0; j < 24; ++j) {
          const size_t at = (s * 64 + t) * 288 + p * 144 + j * 6;
          float a[9], b[9];
          Rot6dToRotmat(got.rot6d.data() + at, a);   // Gram-Schmidt
          Rot6dToRotmat(want.rot6d.data() + at, b);
          for (int i = 0; i < 9; ++i) {
            worst_rot = std::max(worst_rot, static_cast<double>(std::abs(a[i] - b[i])));
          }
        }
        for (int k = 0; k < 3; ++k) {
          const size_t at = (s * 64 + t) * 6 + p * 3 + k;
          worst_root = std::max(
              worst_root, static_cast<double>(std::abs(got.root[at] - want.root[at])));
        }
      }
    }
    for (int p = 0; p < people; ++p) {
      for (int i = 0; i < 72; ++i) {
        EXPECT_FLOAT_EQ(got.mean_pose[s * 144 + p * 72 + i],
                        want.mean_pose[s * 144 + p * 72 + i]);
      }
    }
  }
  EXPECT_LT(worst_rot, tol);
  EXPECT_LT(worst_root, tol);
  std::printf("round trip: worst rotation entry %.3g, worst root %.3g m\n",
              worst_rot, worst_root);
}

absl::StatusOr<SmplxDatasetParts> Convert(const std::string& dir) {
  absl::StatusOr<std::vector<SmplxManifestEntry>> entries =
      ReadSmplxManifest(dir + "/motions.tsv");
  if (!entries.ok()) return entries.status();
  return BuildSmplxDataset(*entries, "motions.tsv",
                           SmplxTargetFromManifest(Teacher().manifest()),
                           nullptr, SmplxDatasetOptions{});
}

TEST(SmplxRoundTripTest, NativeFilesConvertBackToTheDistilledData) {
  const std::string dir = Dir("native");
  const std::vector<Motion> motions = Motions(false);
  ASSERT_EQ(motions.size(), static_cast<size_t>(Distilled().size));
  ASSERT_TRUE(WriteFileAtomically(dir + "/motions.tsv",
                                  WriteSmplxFiles(motions, dir)).ok());
  absl::StatusOr<SmplxDatasetParts> parts = Convert(dir);
  ASSERT_TRUE(parts.ok()) << parts.status();
  ExpectMatchesDistilled(parts->train, 2e-5);
}

TEST(SmplxRoundTripTest, UpsampledFilesResampleBackToTheNativeFrames) {
  const std::string dir = Dir("upsampled");
  const std::vector<Motion> motions = Motions(true);
  ASSERT_EQ(motions[0].fps, 30.0f);
  ASSERT_TRUE(WriteFileAtomically(dir + "/motions.tsv",
                                  WriteSmplxFiles(motions, dir)).ok());
  absl::StatusOr<SmplxDatasetParts> parts = Convert(dir);
  ASSERT_TRUE(parts.ok()) << parts.status();
  ExpectMatchesDistilled(parts->train, 2e-5);
}

int RunShell(const std::string& command, std::string* output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) {
    output->append(buffer.data(), n);
  }
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool Exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

TEST(SmplxRoundTripTest, TheToolConvertsAndTheDataTrainsAndServes) {
  const std::string dir = Dir("tool");
  const std::string checkpoint = dir + "/teacher.mugl";
  ASSERT_TRUE(WriteCheckpoint(checkpoint, TeacherCheckpoint()).ok());
  const std::string manifest = WriteSmplxFiles(Motions(false), dir);
  ASSERT_TRUE(WriteFileAtomically(dir + "/motions.tsv", manifest).ok());
  const std::string tool = std::string(MUGL_BINARY_DIR) + "/tools/mugl-dataset";
  std::string output;
  ASSERT_EQ(RunShell(tool + " --manifest " + dir + "/motions.tsv --checkpoint " +
                         checkpoint + " --out " + dir + "/data.h5",
                     &output),
            0)
      << output;
  EXPECT_THAT(output, HasSubstr(dir + "/data.h5 (12 samples)"));
  absl::StatusOr<MotionDataset> data = ReadMotionDataset(dir + "/data.h5");
  ASSERT_TRUE(data.ok()) << data.status();
  ExpectMatchesDistilled(*data, 2e-5);

  // A bad line: a clear error naming it, and nothing written.
  ASSERT_TRUE(WriteFileAtomically(dir + "/bad.tsv",
                                  manifest + "class_019\tclass0_0.npz\n").ok());
  output.clear();
  EXPECT_EQ(RunShell(tool + " --manifest " + dir + "/bad.tsv --checkpoint " +
                         checkpoint + " --out " + dir + "/bad.h5 --held-out-fraction 0.25",
                     &output),
            1);
  EXPECT_THAT(output, HasSubstr("bad.tsv line 13 (class_019): class "
                                "'class_019' is a two-person class, but no "
                                "person-2 file is given"));
  EXPECT_FALSE(Exists(dir + "/bad.h5"));
  EXPECT_FALSE(Exists(dir + "/bad.train.h5"));
  EXPECT_FALSE(Exists(dir + "/bad.heldout.h5"));

  // A short training run on the converted data; its checkpoint serves.
  TrainOptions o;
  o.data_path = dir + "/data.h5";
  o.out_dir = Dir("run");
  o.batch_size = 4;
  o.epochs = 2;
  o.threads = 1;
  o.seed = 11;
  o.save_every = 0;
  o.manifest_from = checkpoint;
  auto trainer = Trainer::Create(o);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  absl::StatusOr<TrainSummary> summary = (*trainer)->Run(nullptr, {});
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(summary->epochs_done, 2);
  absl::StatusOr<std::unique_ptr<Generator>> trained =
      Generator::Load(summary->last_checkpoint);
  ASSERT_TRUE(trained.ok()) << trained.status();
  EXPECT_EQ((*trained)->manifest().provenance.kind, "trained");
  absl::StatusOr<std::vector<Motion>> served =
      (*trained)->GenerateRequest(19, 1, 2, 0, {});
  ASSERT_TRUE(served.ok()) << served.status();
  EXPECT_EQ((*served)[0].num_people, 2);
}

}  // namespace
}  // namespace mugl
