// The JSON export: schema fields, exact floats, and that the documented
// formula joints = FK(rest_pose, rotations) + trajectory holds in both frames.
#include "motion/export/json_writer.h"

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "motion/export/export_context.h"
#include "motion/export/joint_names.h"
#include "motion/motion.h"
#include "tests/motion/export/fk_reference.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

using ::mugl::testing::Mat3;
using ::mugl::testing::Vec3;

nlohmann::json Parse(const std::string& text) {
  return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
}

void ExpectDocumentMatches(const nlohmann::json& doc, const Motion& m,
                           const ExportContext& context) {
  ASSERT_TRUE(doc.is_object());
  EXPECT_EQ(doc["schema"], "mugl.motion.v1");
  EXPECT_EQ(doc["model_version"], context.model_version);
  EXPECT_EQ(doc["class_id"], m.class_id);
  EXPECT_EQ(doc["class_name"], context.class_names[m.class_id]);
  EXPECT_EQ(doc["seed"].get<uint64_t>(), m.seed);
  EXPECT_EQ(doc["index"].get<int64_t>(), m.index);
  EXPECT_EQ(doc["num_people"], m.num_people);
  EXPECT_EQ(doc["num_frames"], m.num_frames);
  EXPECT_EQ(doc["fps"].get<float>(), m.fps);
  EXPECT_EQ(doc["frame"],
            m.frame == CoordinateFrame::kCamera ? "camera" : "y_up_centered");
  EXPECT_EQ(doc["units"], "metres");
  EXPECT_EQ(doc["joint_names"].get<std::vector<std::string>>(),
            MuglJointNames());
  EXPECT_EQ(doc["parents"].get<std::vector<int>>(), context.skeleton.parents);
  const int joints = context.skeleton.num_joints();
  ASSERT_EQ(doc["rest_pose"].size(), static_cast<size_t>(joints));
  ASSERT_EQ(doc["joints"].size(), static_cast<size_t>(m.num_frames));
  ASSERT_EQ(doc["trajectory"].size(), static_cast<size_t>(m.num_frames));
  ASSERT_EQ(doc.contains("rotations"), !m.rotations.empty());
  // Every float reads back to the same float32.
  for (int t = 0; t < m.num_frames; ++t) {
    ASSERT_EQ(doc["joints"][t].size(), static_cast<size_t>(m.num_people));
    for (int p = 0; p < m.num_people; ++p) {
      const size_t slot = static_cast<size_t>(t) * m.num_people + p;
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(doc["trajectory"][t][p][k].get<float>(),
                  m.trajectory[slot * 3 + k]);
      }
      ASSERT_EQ(doc["joints"][t][p].size(), static_cast<size_t>(joints));
      for (int j = 0; j < joints; ++j) {
        for (int k = 0; k < 3; ++k) {
          ASSERT_EQ(doc["joints"][t][p][j][k].get<float>(),
                    m.joints[(slot * joints + j) * 3 + k]);
        }
        if (m.rotations.empty()) continue;
        for (int k = 0; k < 4; ++k) {
          ASSERT_EQ(doc["rotations"][t][p][j][k].get<float>(),
                    m.rotations[(slot * joints + j) * 4 + k]);
        }
      }
    }
  }
}

// joints[t][p] == FK(rest_pose, parents, rotations[t][p]) + trajectory[t][p],
// from the document alone.
void ExpectFkFormulaHolds(const nlohmann::json& doc) {
  const std::vector<int> parents = doc["parents"].get<std::vector<int>>();
  std::vector<Vec3> rest;
  for (const auto& v : doc["rest_pose"]) {
    rest.push_back(
        {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()});
  }
  double worst = 0;
  for (size_t t = 0; t < doc["joints"].size(); ++t) {
    for (size_t p = 0; p < doc["joints"][t].size(); ++p) {
      std::vector<Mat3> local;
      for (const auto& q : doc["rotations"][t][p]) {
        local.push_back(testing::QuatToMat(q[0], q[1], q[2], q[3]));
      }
      const auto& tr = doc["trajectory"][t][p];
      const std::vector<Vec3> fk =
          testing::ReferenceFk(rest, parents, local, {tr[0], tr[1], tr[2]});
      for (size_t j = 0; j < parents.size(); ++j) {
        for (int k = 0; k < 3; ++k) {
          worst = std::max(
              worst,
              std::abs(fk[j][k] - doc["joints"][t][p][j][k].get<double>()));
        }
      }
    }
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(JsonWriterTest, TwoPersonMotionInBothFrames) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int two = testing::ClassWithPeople(generator, 2);
  for (CoordinateFrame frame :
       {CoordinateFrame::kCamera, CoordinateFrame::kYUpCentered}) {
    OutputOptions options;
    options.frame = frame;
    const std::vector<Motion> motions =
        testing::Generate(generator, two, 7, 2, options);
    for (const Motion& m : motions) {
      ASSERT_EQ(m.num_people, 2);
      absl::StatusOr<std::string> text = MotionJsonText(m, context);
      ASSERT_TRUE(text.ok()) << text.status();
      EXPECT_EQ(text->back(), '\n');
      const nlohmann::json doc = Parse(*text);
      ASSERT_FALSE(doc.is_discarded());
      ExpectDocumentMatches(doc, m, context);
      ExpectFkFormulaHolds(doc);
      // The same motion always gives the same bytes.
      EXPECT_EQ(*MotionJsonText(m, context), *text);
    }
  }
}

TEST(JsonWriterTest, KeysInDocumentedOrder) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const Motion m = testing::Generate(generator, 0, 1, 1, {})[0];
  absl::StatusOr<MotionJson> doc = MotionToJson(m, context);
  ASSERT_TRUE(doc.ok()) << doc.status();
  std::vector<std::string> keys;
  for (auto it = doc->begin(); it != doc->end(); ++it) keys.push_back(it.key());
  const std::vector<std::string> want = {
      "schema",      "model_version", "class_id",          "class_name",
      "seed",        "index",         "num_people",        "num_frames",
      "fps",         "frame",         "frame_description", "units",
      "joint_names", "parents",       "rest_pose",         "joints",
      "trajectory",  "rotations"};
  EXPECT_EQ(keys, want);
}

TEST(JsonWriterTest, UpsampledWithoutRotationsAndOddClassNames) {
  const Generator& generator = testing::RandomGenerator();
  ExportContext context = testing::ContextOf(generator);
  context.class_names[0] = "bad \xff utf-8 </script>";
  OutputOptions options;
  options.upsample = true;
  options.include_rotations = false;
  const Motion m = testing::Generate(generator, 0, 3, 1, options)[0];
  EXPECT_EQ(m.fps, 30.0f);
  absl::StatusOr<std::string> text = MotionJsonText(m, context);
  ASSERT_TRUE(text.ok()) << text.status();
  const nlohmann::json doc = Parse(*text);
  ASSERT_FALSE(doc.is_discarded());
  EXPECT_FALSE(doc.contains("rotations"));
  EXPECT_EQ(doc["num_frames"], m.num_frames);
  EXPECT_EQ(doc["fps"], 30.0);
  EXPECT_NE(doc["class_name"].get<std::string>().find("</script>"),
            std::string::npos);
}

TEST(JsonWriterTest, RefusesBadInput) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  Motion m = testing::Generate(generator, 0, 1, 1, {})[0];
  m.joints.pop_back();
  EXPECT_EQ(MotionJsonText(m, context).status().code(),
            absl::StatusCode::kInvalidArgument);
  ExportContext bad = context;
  bad.joint_names.clear();
  EXPECT_EQ(MotionJsonText(testing::Generate(generator, 0, 1, 1, {})[0], bad)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mugl
