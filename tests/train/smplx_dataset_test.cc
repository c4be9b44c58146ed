// SMPL-X motion files -> training samples: the frames (a known camera-frame
// pose through z-up and y-up files back exactly), resampling to 7.5 fps
// (known rotations and roots at 30 and 20 fps), cut, pad, mask, seq,
// placement, the split, and the refusals.
#include "train/smplx_dataset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "model/random_checkpoint.h"
#include "motion/file_io.h"
#include "motion/rotation.h"
#include "tests/train/smplx_test_files.h"

namespace mugl {
namespace {

using smplx_test::AxisAngle;
using smplx_test::CameraPerson;
using smplx_test::FileOptions;
using smplx_test::Mat3;
using ::testing::HasSubstr;

constexpr int kOnePerson = 0;   // SyntheticManifest: class_000, one person
constexpr int kTwoPerson = 19;  // class_019, two people

const SmplxTarget& Target() {
  static const SmplxTarget* target =
      new SmplxTarget(SmplxTargetFromManifest(SyntheticManifest("t")));
  return *target;
}

std::vector<double> Rest(double shift = 0) {
  std::vector<double> rest(72);
  for (int i = 0; i < 72; ++i) rest[i] = 0.01 * i - 0.3 + shift;
  return rest;
}

// A person whose joint j at time s (seconds) is rotated about a fixed axis
// by (0.1 + 0.05 j) + w_j s, and whose root joint moves linearly.
CameraPerson MovingPerson(int frames, double fps, double phase = 0) {
  CameraPerson p;
  p.frames = frames;
  p.rest = Rest(phase);
  for (int t = 0; t < frames; ++t) {
    const double s = t / fps;
    for (int j = 0; j < 24; ++j) {
      std::array<double, 3> axis = {std::sin(j + 1.0), std::cos(2.0 * j),
                                    0.5 + phase};
      const double n =
          std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
      for (double& a : axis) a /= n;
      p.rotations.push_back(
          AxisAngle(axis, 0.1 + 0.05 * j + (0.3 + 0.02 * j) * s + phase));
    }
    p.root.push_back({0.2 + 0.3 * s + phase, -0.1 - 0.05 * s, 2.8 - 0.2 * s});
  }
  return p;
}

SmplxMotionFile ParsedFile(const CameraPerson& p, const FileOptions& o,
                           const std::string& name = "p.npz") {
  absl::StatusOr<SmplxMotionFile> file =
      ParseSmplxMotionFile(smplx_test::SmplxFileBytes(p, o), name);
  EXPECT_TRUE(file.ok()) << file.status();
  return *file;
}

// The rotation a sample holds for person p, frame t, joint j.
Mat3 SampleRotation(const SmplxSample& s, int t, int p, int j) {
  float r9[9];
  Rot6dToRotmat(s.rot6d.data() + t * 288 + p * 144 + j * 6, r9);
  Mat3 m;
  for (int i = 0; i < 9; ++i) m[i] = r9[i];
  return m;
}

void ExpectNear(const Mat3& a, const Mat3& b, double tol,
                const std::string& what) {
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(a[i], b[i], tol) << what << " [" << i << "]";
}

TEST(SmplxDatasetTest, AKnownPoseRoundTripsThroughZUpAndYUpFiles) {
  const CameraPerson p = MovingPerson(6, 7.5);
  for (bool z_up : {true, false}) {
    FileOptions o;
    o.z_up = z_up;
    o.camera_centre = p.root[0];
    const SmplxMotionFile file = ParsedFile(p, o);
    absl::StatusOr<SmplxSample> s =
        ConvertSmplxSample(kOnePerson, file, p.rest, nullptr, nullptr, {}, {},
                           Target(), SmplxDatasetOptions{});
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_EQ(s->length, 6);
    for (int t = 0; t < 6; ++t) {
      for (int j = 0; j < 24; ++j) {
        ExpectNear(SampleRotation(*s, t, 0, j), p.rotations[t * 24 + j], 1e-6,
                   "z_up " + std::to_string(z_up) + " frame " +
                       std::to_string(t) + " joint " + std::to_string(j));
      }
      for (int a = 0; a < 3; ++a) {
        // The file's root is the trajectory: root joint = J_0 + root.
        EXPECT_NEAR(s->root[t * 6 + a], p.root[t][a] - p.rest[a], 1e-6);
      }
    }
    for (int i = 0; i < 72; ++i) {
      EXPECT_FLOAT_EQ(s->mean_pose[i], static_cast<float>(p.rest[i]));
    }
  }
}

TEST(SmplxDatasetTest, AForeignUpAxisIsTheDefaultOnlyWithoutMetadata) {
  const CameraPerson p = MovingPerson(3, 7.5);
  FileOptions o;
  o.z_up = false;           // a y-up file...
  o.with_metadata = false;  // ...that does not say so
  const SmplxMotionFile file = ParsedFile(p, o);
  SmplxDatasetOptions y;
  y.default_up = SmplxFileUp::kY;
  absl::StatusOr<SmplxSample> right = ConvertSmplxSample(
      kOnePerson, file, p.rest, nullptr, nullptr, {}, {}, Target(), y);
  absl::StatusOr<SmplxSample> wrong = ConvertSmplxSample(
      kOnePerson, file, p.rest, nullptr, nullptr, {}, {}, Target(), {});
  ASSERT_TRUE(right.ok() && wrong.ok());
  ExpectNear(SampleRotation(*right, 2, 0, 0), p.rotations[2 * 24], 1e-6, "y");
  EXPECT_GT(
      std::abs(SampleRotation(*wrong, 2, 0, 0)[4] - p.rotations[48][4]) +
          std::abs(SampleRotation(*wrong, 2, 0, 0)[5] - p.rotations[48][5]),
      1e-3);
}

TEST(SmplxDatasetTest, ResamplesToTheModelsRateBySlerpAndLinearRoots) {
  // 30 fps: every 4th frame; 20 fps: between frames (slerp of a rotation
  // about a fixed axis at a constant rate is exact, as is a linear root).
  for (double fps : {30.0, 20.0, 7.5, 12.0}) {
    const int frames = static_cast<int>(3.0 * fps) + 1;  // 3 s
    const CameraPerson p = MovingPerson(frames, fps);
    FileOptions o;
    o.fps = fps;
    o.camera_centre = p.root[0];
    const SmplxMotionFile file = ParsedFile(p, o);
    absl::StatusOr<SmplxSample> s =
        ConvertSmplxSample(kOnePerson, file, p.rest, nullptr, nullptr, {}, {},
                           Target(), SmplxDatasetOptions{});
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_EQ(s->length, 23) << fps;  // 0, 1/7.5, ..., 22/7.5 = 2.93 s
    const CameraPerson truth = MovingPerson(23, 7.5);
    for (int t = 0; t < 23; ++t) {
      for (int j = 0; j < 24; ++j) {
        ExpectNear(SampleRotation(*s, t, 0, j), truth.rotations[t * 24 + j],
                   2e-6,
                   std::to_string(fps) + " fps, frame " + std::to_string(t));
      }
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(s->root[t * 6 + a], truth.root[t][a] - p.rest[a], 2e-6);
      }
    }
  }
}

TEST(SmplxDatasetTest, CutsPadsAndMasksLikeTheDistilledData) {
  const CameraPerson p = MovingPerson(400, 30.0);  // 13.3 s
  FileOptions o;
  o.fps = 30.0;
  o.camera_centre = p.root[0];
  const SmplxMotionFile file = ParsedFile(p, o);
  // Longer than 64 frames: the first 64 are kept.
  absl::StatusOr<SmplxSample> cut = ConvertSmplxSample(
      kOnePerson, file, p.rest, nullptr, nullptr, {}, {}, Target(), {});
  ASSERT_TRUE(cut.ok()) << cut.status();
  EXPECT_EQ(cut->length, 64);
  ExpectNear(SampleRotation(*cut, 63, 0, 5), p.rotations[63 * 4 * 24 + 5], 1e-6,
             "frame 63");
  // A window: 1 s to 3 s is 16 frames, the first at 1 s.
  absl::StatusOr<SmplxSample> window = ConvertSmplxSample(
      kOnePerson, file, p.rest, nullptr, nullptr, 1.0, 3.0, Target(), {});
  ASSERT_TRUE(window.ok()) << window.status();
  EXPECT_EQ(window->length, 16);
  ExpectNear(SampleRotation(*window, 0, 0, 3), p.rotations[30 * 24 + 3], 1e-6,
             "window start");
  // Short: 9 frames at 30 fps are 3 at 7.5; the last repeats to frame 63.
  CameraPerson short_p = MovingPerson(9, 30.0);
  o.camera_centre = short_p.root[0];
  const SmplxMotionFile short_file = ParsedFile(short_p, o);
  for (SeqCurve curve :
       {SeqCurve::kOverLengthMinusOne, SeqCurve::kOverLength}) {
    SmplxDatasetOptions options;
    options.curve = curve;
    absl::StatusOr<SmplxSample> s =
        ConvertSmplxSample(kOnePerson, short_file, short_p.rest, nullptr,
                           nullptr, {}, {}, Target(), options);
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_EQ(s->length, 3);
    for (int t = 3; t < 64; ++t) {
      for (int i = 0; i < 288; ++i) {
        ASSERT_EQ(s->rot6d[t * 288 + i], s->rot6d[2 * 288 + i]) << t;
      }
      for (int i = 0; i < 6; ++i)
        ASSERT_EQ(s->root[t * 6 + i], s->root[12 + i]);
    }
    std::vector<float> seq(64);
    TargetSeqCurve(3, 64, curve, seq.data());
    EXPECT_EQ(s->seq, seq);
    for (int t = 0; t < 64; ++t) {
      for (int i = 0; i < 144; ++i) {
        // One-person class: person 2 is never valid.
        const float want = i < 72 && t < 3 ? 1.0f : 0.0f;
        ASSERT_EQ(s->mask[t * 144 + i], want) << t << " " << i;
      }
    }
    // Person 2 of a one-person class is person 1's copy (displacement 0).
    for (int t = 0; t < 64; ++t) {
      for (int i = 0; i < 144; ++i) {
        ASSERT_EQ(s->rot6d[t * 288 + 144 + i], s->rot6d[t * 288 + i]);
      }
      for (int a = 0; a < 3; ++a)
        ASSERT_EQ(s->root[t * 6 + 3 + a], s->root[t * 6 + a]);
    }
  }
}

TEST(SmplxDatasetTest, TwoPeopleShareOnePlacement) {
  const CameraPerson p1 = MovingPerson(30, 30.0);
  const CameraPerson p2 = MovingPerson(30, 30.0, 0.4);
  FileOptions o1, o2;
  o1.fps = o2.fps = 30.0;
  o2.person = 2;
  // Foreign files: no camera_centre; their W origin is anywhere.
  o1.with_camera_centre = o2.with_camera_centre = false;
  o1.camera_centre = o2.camera_centre = {5, 6, 7};
  const SmplxMotionFile f1 = ParsedFile(p1, o1, "a_p1.npz");
  const SmplxMotionFile f2 = ParsedFile(p2, o2, "a_p2.npz");
  for (bool given : {true, false}) {
    SmplxDatasetOptions options;
    if (given) options.place_at = std::array<double, 3>{0.5, 0.25, 3.0};
    const std::array<double, 3> place =
        given ? *options.place_at : kDefaultPlaceTwoPerson;
    absl::StatusOr<SmplxSample> s = ConvertSmplxSample(
        kTwoPerson, f1, p1.rest, &f2, &p2.rest, {}, {}, Target(), options);
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_EQ(s->length, 8);
    for (int t = 0; t < 8; ++t) {
      for (int a = 0; a < 3; ++a) {
        const double shift = place[a] - p1.root[0][a];  // moved as a whole
        EXPECT_NEAR(s->root[t * 6 + a] + p1.rest[a], p1.root[t * 4][a] + shift,
                    1e-6);
        EXPECT_NEAR(s->root[t * 6 + 3 + a] + p2.rest[a],
                    p2.root[t * 4][a] + shift, 1e-6);
      }
      ExpectNear(SampleRotation(*s, t, 1, 0), p2.rotations[t * 4 * 24], 1e-6,
                 "person 2 root");
      for (int i = 0; i < 144; ++i) {
        ASSERT_EQ(s->mask[t * 144 + i], 1.0f);
      }
    }
    for (int i = 0; i < 72; ++i) {
      EXPECT_FLOAT_EQ(s->mean_pose[72 + i], static_cast<float>(p2.rest[i]));
    }
  }
  // The one-person default differs from the two-person one.
  absl::StatusOr<SmplxSample> alone = ConvertSmplxSample(
      kOnePerson, f1, p1.rest, nullptr, nullptr, {}, {}, Target(), {});
  ASSERT_TRUE(alone.ok());
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(alone->root[a] + p1.rest[a], kDefaultPlaceOnePerson[a], 1e-6);
  }
}

TEST(SmplxDatasetTest, RefusesSamplesThatDoNotFit) {
  const CameraPerson p = MovingPerson(30, 30.0);
  FileOptions o;
  o.fps = 30.0;
  const SmplxMotionFile f1 = ParsedFile(p, o, "a_p1.npz");
  o.person = 2;
  const SmplxMotionFile f2 = ParsedFile(p, o, "a_p2.npz");
  o.fps = 60.0;
  const SmplxMotionFile f2_fast = ParsedFile(p, o, "fast_p2.npz");
  o.fps = 30.0;
  const SmplxMotionFile f2_short =
      ParsedFile(MovingPerson(20, 30.0), o, "short_p2.npz");
  const std::vector<double> rest = p.rest;
  auto message = [&](int c, const SmplxMotionFile& a, const SmplxMotionFile* b,
                     std::optional<double> start = {}) {
    absl::StatusOr<SmplxSample> s = ConvertSmplxSample(
        c, a, rest, b, b ? &rest : nullptr, start, {}, Target(), {});
    EXPECT_FALSE(s.ok());
    return std::string(s.status().message());
  };
  EXPECT_THAT(message(kOnePerson, f1, &f2),
              HasSubstr("'class_000' is a one-person class, but a person-2 "
                        "file is given: a_p2.npz"));
  EXPECT_THAT(message(kTwoPerson, f1, nullptr),
              HasSubstr("two-person class, but no person-2 file is given for "
                        "a_p1.npz"));
  EXPECT_THAT(message(kTwoPerson, f1, &f2_fast),
              HasSubstr("disagree on the frame rate: a_p1.npz is 30 fps, "
                        "fast_p2.npz is 60 fps"));
  EXPECT_THAT(message(kTwoPerson, f1, &f2_short),
              HasSubstr("disagree on the length: a_p1.npz has 30 frames, "
                        "short_p2.npz has 20"));
  EXPECT_THAT(message(kTwoPerson, f2, &f1),
              HasSubstr("a_p2.npz: key 'mugl_metadata': the file is person 2"));
  EXPECT_THAT(message(kOnePerson, f1, nullptr, 1.5),
              HasSubstr("a_p1.npz: the start 1.5 s is past the motion's end"));
  EXPECT_THAT(message(120, f1, nullptr),
              HasSubstr("class 120 is out of range"));

  // No rest joints and no body model.
  FileOptions foreign;
  foreign.with_rest_joints = false;
  foreign.with_metadata = false;
  const SmplxMotionFile bare = ParsedFile(p, foreign, "amass.npz");
  EXPECT_THAT(SmplxRestJoints(bare, nullptr).status().message(),
              HasSubstr("amass.npz: key 'mugl_rest_joints': missing, and "
                        "without --body-model"));
  EXPECT_EQ(*SmplxRestJoints(f1, nullptr), rest);
}

std::string Dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/smplx_dataset_test_" +
                          std::to_string(getpid()) + "_" + name;
  EXPECT_TRUE(EnsureDirectory(dir).ok());
  return dir;
}

void WriteFile(const std::string& path, const std::string& bytes) {
  ASSERT_TRUE(WriteFileAtomically(path, bytes).ok()) << path;
}

TEST(SmplxDatasetTest, BuildsSplitsAndWritesAManifestsSamples) {
  const std::string dir = Dir("build");
  FileOptions o;
  o.fps = 30.0;
  std::string manifest;
  for (int i = 0; i < 8; ++i) {
    const CameraPerson p = MovingPerson(20 + 8 * i, 30.0, 0.01 * i);
    o.camera_centre = p.root[0];
    const std::string name = "m" + std::to_string(i);
    o.person = 1;
    WriteFile(dir + "/" + name + "_p1.npz", smplx_test::SmplxFileBytes(p, o));
    o.person = 2;
    WriteFile(dir + "/" + name + "_p2.npz", smplx_test::SmplxFileBytes(p, o));
    manifest += i % 2 == 0 ? "class_000\t" + name + "_p1.npz\n"
                           : "19\t" + name + "_p1.npz\t" + name + "_p2.npz\n";
  }
  WriteFile(dir + "/m.tsv", manifest);
  absl::StatusOr<std::vector<SmplxManifestEntry>> entries =
      ReadSmplxManifest(dir + "/m.tsv");
  ASSERT_TRUE(entries.ok()) << entries.status();
  SmplxDatasetOptions options;
  options.held_out_fraction = 0.25;
  options.seed = 4;
  absl::StatusOr<SmplxDatasetParts> parts =
      BuildSmplxDataset(*entries, "m.tsv", Target(), nullptr, options);
  ASSERT_TRUE(parts.ok()) << parts.status();
  EXPECT_EQ(parts->train.size, 6);
  EXPECT_EQ(parts->held_out.size, 2);  // one of each class
  EXPECT_NE(parts->held_out.labels[0], parts->held_out.labels[1]);
  for (const MotionDataset* d : {&parts->train, &parts->held_out}) {
    EXPECT_TRUE(ValidateMotionDataset(*d).ok());
  }
  absl::StatusOr<std::vector<std::string>> written =
      WriteSmplxDataset(dir + "/out.h5", *parts, true);
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_EQ(*written, (std::vector<std::string>{dir + "/out.train.h5",
                                                dir + "/out.heldout.h5"}));
  absl::StatusOr<MotionDataset> back = ReadMotionDataset(dir + "/out.train.h5");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->rot6d, parts->train.rot6d);
  EXPECT_EQ(back->lengths, parts->train.lengths);

  // Errors name the manifest line and the class.
  const std::string bad_lines[] = {
      "hugging\tm0_p1.npz\n",
      "class_000\tmissing.npz\n",
      "19\tm1_p1.npz\n",
  };
  const std::string wants[] = {
      "m.tsv line 2 (hugging): class: unknown",
      "m.tsv line 2 (class_000): ",
      "m.tsv line 2 (19): class 'class_019' is a two-person class",
  };
  for (int i = 0; i < 3; ++i) {
    absl::StatusOr<std::vector<SmplxManifestEntry>> e = ParseSmplxManifest(
        "class_000\tm0_p1.npz\n" + bad_lines[i], "m.tsv", dir);
    ASSERT_TRUE(e.ok());
    absl::StatusOr<SmplxDatasetParts> p =
        BuildSmplxDataset(*e, "m.tsv", Target(), nullptr, {});
    ASSERT_FALSE(p.ok());
    EXPECT_THAT(p.status().message(), HasSubstr(wants[i]));
  }
  EXPECT_THAT(
      BuildSmplxDataset(*ParseSmplxManifest("0\tmissing.npz\n", "m", dir), "m",
                        Target(), nullptr, {})
          .status()
          .message(),
      HasSubstr("missing.npz"));
}

}  // namespace
}  // namespace mugl
