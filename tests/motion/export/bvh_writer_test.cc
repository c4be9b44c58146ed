// The BVH export, read back by two readers that share no code with the
// writer: the small reader in bvh_test_reader.h, and three.js's BVHLoader run
// by node (tests/client/node/bvh_fk.mjs; skipped if node or the package is
// not installed). Forward kinematics of what they read must reproduce the
// motion's joint positions, y-up, within 1e-4 m, for motions of a random
// checkpoint and (when present) of the published weights.
#include "motion/export/bvh_writer.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "motion/export/export_context.h"
#include "motion/export/exporter.h"
#include "motion/export/file_stem.h"
#include "motion/export/joint_names.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "tests/common/shared_data.h"
#include "tests/motion/export/bvh_test_reader.h"
#include "tests/motion/export/node_runner.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

using ::mugl::testing::BvhFile;
using ::mugl::testing::BvhTestReader;
using ::mugl::testing::Vec3;

constexpr double kTolerance = 1e-4;  // metres

// The motion's joints of `person` in frame t, y-up: as they are for a y-up
// motion; for a camera-frame one, (x, -y, -z) minus that of person 1's root
// in frame 0 (ARCHITECTURE.md, motion/motion.h).
std::vector<Vec3> ExpectedYUp(const Motion& m, int t, int person) {
  const int joints = kMuglNumJoints;
  std::vector<Vec3> out(joints);
  const float* base = m.joints.data();
  const float* at =
      base + ((static_cast<size_t>(t) * m.num_people + person) * joints) * 3;
  for (int j = 0; j < joints; ++j) {
    const float* p = at + j * 3;
    if (m.frame == CoordinateFrame::kYUpCentered) {
      out[j] = {p[0], p[1], p[2]};
    } else {
      out[j] = {double{p[0]} - base[0], -double{p[1]} + base[1],
                -double{p[2]} + base[2]};
    }
  }
  return out;
}

// Index of each joint name in MuglJointNames(), by position in `names`
// (-1 for end sites and unknown names).
std::vector<int> MuglIndices(const std::vector<std::string>& names) {
  const std::vector<std::string>& mugl = MuglJointNames();
  std::vector<int> out;
  for (const std::string& name : names) {
    auto it = std::find(mugl.begin(), mugl.end(), name);
    out.push_back(it == mugl.end() ? -1 : static_cast<int>(it - mugl.begin()));
  }
  return out;
}

// Largest distance between read positions [frame][file joint] and the
// motion's, over the named joints; every MUGL joint must appear once.
double WorstError(const std::vector<std::vector<Vec3>>& read,
                  const std::vector<int>& mugl_index, const Motion& m,
                  int person) {
  int named = 0;
  for (int index : mugl_index) named += index >= 0;
  EXPECT_EQ(named, kMuglNumJoints);
  EXPECT_EQ(read.size(), static_cast<size_t>(m.num_frames));
  double worst = 0;
  for (size_t t = 0; t < read.size(); ++t) {
    const std::vector<Vec3> want = ExpectedYUp(m, static_cast<int>(t), person);
    for (size_t i = 0; i < mugl_index.size(); ++i) {
      if (mugl_index[i] < 0) continue;
      for (int k = 0; k < 3; ++k) {
        worst =
            std::max(worst, std::abs(read[t][i][k] - want[mugl_index[i]][k]));
      }
    }
  }
  return worst;
}

// Reads `text` with the test's own reader and checks it against person
// `person` of `m`.
void ExpectReaderReproduces(const std::string& text, const Motion& m,
                            int person) {
  BvhFile file;
  std::string error;
  ASSERT_TRUE(BvhTestReader::Parse(text, &file, &error)) << error;
  EXPECT_EQ(file.num_roots, 1);
  EXPECT_EQ(file.num_frames, m.num_frames);
  EXPECT_NEAR(file.frame_time, 1.0 / m.fps, 1e-7);
  std::vector<std::string> names;
  for (const auto& joint : file.joints) names.push_back(joint.name);
  const std::vector<int> mugl_index = MuglIndices(names);
  // The tree is MUGL's: each named joint's parent is its MUGL parent; the
  // root alone has position channels.
  for (size_t i = 0; i < file.joints.size(); ++i) {
    const int j = mugl_index[i];
    if (j < 0) {
      EXPECT_EQ(file.joints[i].name, "") << "unknown joint name";
      EXPECT_TRUE(file.joints[i].channels.empty());
      continue;
    }
    const int parent = file.joints[i].parent;
    EXPECT_EQ(parent < 0 ? -1 : mugl_index[parent], kMuglParents[j])
        << file.joints[i].name;
    EXPECT_EQ(file.joints[i].channels.size(), j == 0 ? 6u : 3u);
  }
  const double worst =
      WorstError(BvhTestReader::WorldPositions(file), mugl_index, m, person);
  EXPECT_LT(worst, kTolerance) << "motion " << m.index << " person " << person;
}

void ExpectMotionRoundTrips(const Motion& m, const ExportContext& context) {
  for (int p = 0; p < m.num_people; ++p) {
    absl::StatusOr<std::string> text = MotionToBvh(m, context, p);
    ASSERT_TRUE(text.ok()) << text.status();
    ExpectReaderReproduces(*text, m, p);
  }
}

TEST(BvhWriterTest, RandomCheckpointTwoPeopleCameraFrame) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int two = testing::ClassWithPeople(generator, 2);
  for (const Motion& m : testing::Generate(generator, two, 7, 3, {})) {
    ASSERT_EQ(m.num_people, 2);
    ExpectMotionRoundTrips(m, context);
  }
}

TEST(BvhWriterTest, RandomCheckpointOnePersonYUpUpsampled) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  OutputOptions options;
  options.frame = CoordinateFrame::kYUpCentered;
  options.upsample = true;
  const int one = testing::ClassWithPeople(generator, 1);
  for (const Motion& m : testing::Generate(generator, one, 3, 2, options)) {
    ASSERT_EQ(m.num_people, 1);
    EXPECT_EQ(m.fps, 30.0f);
    ExpectMotionRoundTrips(m, context);
  }
}

int ClassNamed(const Generator& generator, const std::string& name) {
  const std::vector<std::string>& names = generator.manifest().class_names;
  auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

TEST(BvhWriterTest, PublishedWeights) {
  MUGL_SKIP_WITHOUT_SHARED(testing::kPublishedWeightsFile);
  const Generator& generator = *testing::PublishedGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int hugging = ClassNamed(generator, "hugging");
  const int drink = ClassNamed(generator, "drink water");
  ASSERT_GE(hugging, 0);
  ASSERT_GE(drink, 0);
  OutputOptions upsampled;
  upsampled.upsample = true;
  for (const Motion& m : testing::Generate(generator, hugging, 7, 2, {})) {
    ASSERT_EQ(m.num_people, 2);
    ExpectMotionRoundTrips(m, context);
  }
  for (const Motion& m :
       testing::Generate(generator, drink, 11, 2, upsampled)) {
    ExpectMotionRoundTrips(m, context);
  }
}

// The file's rest pose (all channels zero) is an upright T-pose: head above
// pelvis above ankles, wrists out to the sides, in y-up.
TEST(BvhWriterTest, PublishedRestPoseStandsUpright) {
  MUGL_SKIP_WITHOUT_SHARED(testing::kPublishedWeightsFile);
  const Generator& generator = *testing::PublishedGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const Motion m = testing::Generate(generator, 0, 1, 1, {})[0];
  absl::StatusOr<std::string> text = MotionToBvh(m, context, 0);
  ASSERT_TRUE(text.ok()) << text.status();
  BvhFile file;
  std::string error;
  ASSERT_TRUE(BvhTestReader::Parse(*text, &file, &error)) << error;
  for (std::vector<double>& frame : file.frames) {
    std::fill(frame.begin(), frame.end(), 0.0);
  }
  const std::vector<Vec3> rest = BvhTestReader::WorldPositions(file)[0];
  auto at = [&](const std::string& name) {
    for (size_t i = 0; i < file.joints.size(); ++i) {
      if (file.joints[i].name == name) return rest[i];
    }
    ADD_FAILURE() << "no joint " << name;
    return Vec3{};
  };
  EXPECT_GT(at("head")[1], at("pelvis")[1] + 0.4);
  EXPECT_GT(at("pelvis")[1], at("left_ankle")[1] + 0.6);
  EXPECT_GT(at("pelvis")[1], at("right_ankle")[1] + 0.6);
  EXPECT_GT(at("left_wrist")[0], at("pelvis")[0] + 0.4);
  EXPECT_LT(at("right_wrist")[0], at("pelvis")[0] - 0.4);
}

TEST(BvhWriterTest, FileNamesAndErrors) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int two = testing::ClassWithPeople(generator, 2);
  Motion m = testing::Generate(generator, two, 7, 1, {}, 3)[0];
  const std::string stem =
      absl::StrCat("class_", two < 100 ? "0" : "", two, "_seed7_0003");
  EXPECT_EQ(BvhFileNames(m, context),
            (std::vector<std::string>{stem + "_p1.bvh", stem + "_p2.bvh"}));
  EXPECT_EQ(MotionToBvh(m, context, 2).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MotionToBvh(m, context, -1).status().code(),
            absl::StatusCode::kInvalidArgument);
  m.rotations.clear();
  EXPECT_EQ(MotionToBvh(m, context, 0).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(ExportMotions({&m, 1}, ExportFormat::kBvh, testing::MakeTempDir(),
                          context)
                .status()
                .code(),
            absl::StatusCode::kFailedPrecondition);
  const Motion one = testing::Generate(
      generator, testing::ClassWithPeople(generator, 1), 1, 1, {})[0];
  ASSERT_EQ(BvhFileNames(one, context).size(), 1u);
  EXPECT_EQ(BvhFileNames(one, context)[0],
            MotionFileStem(one, context) + ".bvh");
}

// --- three.js's BVHLoader under node ---------------------------------------

void ExpectThreeReproduces(const std::vector<Motion>& motions,
                           const ExportContext& context) {
  const std::string dir = testing::MakeTempDir();
  absl::StatusOr<std::vector<std::string>> paths =
      ExportMotions(motions, ExportFormat::kBvh, dir, context);
  ASSERT_TRUE(paths.ok()) << paths.status();
  size_t next = 0;
  for (const Motion& m : motions) {
    for (int p = 0; p < m.num_people; ++p) {
      ASSERT_LT(next, paths->size());
      const nlohmann::json read =
          testing::RunNodeScript("bvh_fk.mjs", {(*paths)[next++]});
      ASSERT_TRUE(read.is_object());
      const std::vector<std::string> names =
          read["names"].get<std::vector<std::string>>();
      const std::vector<int> mugl_index = MuglIndices(names);
      for (size_t i = 0; i < names.size(); ++i) {
        ASSERT_GE(mugl_index[i], 0) << names[i];
        const int parent = kMuglParents[mugl_index[i]];
        if (parent < 0) {
          EXPECT_TRUE(read["parents"][i].is_null());
        } else {
          EXPECT_EQ(read["parents"][i], MuglJointNames()[parent]);
        }
      }
      if (m.num_frames > 1) {
        EXPECT_NEAR(read["frame_time"].get<double>(), 1.0 / m.fps, 1e-6);
      }
      std::vector<std::vector<Vec3>> positions;
      for (const auto& frame : read["frames"]) {
        std::vector<Vec3> joints;
        for (const auto& v : frame) joints.push_back({v[0], v[1], v[2]});
        positions.push_back(joints);
      }
      EXPECT_LT(WorstError(positions, mugl_index, m, p), kTolerance)
          << (*paths)[next - 1];
    }
  }
  EXPECT_EQ(next, paths->size());
}

TEST(BvhWriterThreeJsTest, RandomCheckpoint) {
  if (!testing::HaveNodePackage("three")) {
    GTEST_SKIP() << "needs node and three.js: npm ci --prefix "
                 << MUGL_SOURCE_DIR << "/tests/client/node";
  }
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  std::vector<Motion> motions = testing::Generate(
      generator, testing::ClassWithPeople(generator, 2), 5, 2, {});
  OutputOptions yup;
  yup.frame = CoordinateFrame::kYUpCentered;
  motions.push_back(testing::Generate(
      generator, testing::ClassWithPeople(generator, 1), 5, 1, yup)[0]);
  ExpectThreeReproduces(motions, context);
}

TEST(BvhWriterThreeJsTest, PublishedWeights) {
  MUGL_SKIP_WITHOUT_SHARED(testing::kPublishedWeightsFile);
  if (!testing::HaveNodePackage("three")) {
    GTEST_SKIP() << "needs node and three.js: npm ci --prefix "
                 << MUGL_SOURCE_DIR << "/tests/client/node";
  }
  const Generator& generator = *testing::PublishedGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int hugging = ClassNamed(generator, "hugging");
  ASSERT_GE(hugging, 0);
  OutputOptions upsampled;
  upsampled.upsample = true;
  std::vector<Motion> motions =
      testing::Generate(generator, hugging, 7, 1, upsampled);
  const int drink = ClassNamed(generator, "drink water");
  ASSERT_GE(drink, 0);
  motions.push_back(testing::Generate(generator, drink, 7, 1, {}, 1)[0]);
  ExpectThreeReproduces(motions, context);
}

}  // namespace
}  // namespace mugl
