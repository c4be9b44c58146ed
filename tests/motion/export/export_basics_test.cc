// Format names, file names, joint names and the checks run before export.
#include <limits>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/export/file_stem.h"
#include "motion/export/html_writer.h"
#include "motion/export/joint_names.h"
#include "motion/export/motion_check.h"
#include "motion/kinematics.h"
#include "motion/manifest.h"
#include "motion/motion.h"

namespace mugl {
namespace {

ExportContext SmallContext() {
  ExportContext context;
  context.class_names = {"Hugging other person", "put on a hat/cap", "!!!"};
  context.joint_names = MuglJointNames();
  std::vector<float> rest(kMuglNumJoints * 3);
  for (int j = 0; j < kMuglNumJoints; ++j) rest[j * 3 + 1] = 0.1f * j;
  context.skeleton = *MakeSkeleton(
      rest, std::vector<int>(kMuglParents, kMuglParents + kMuglNumJoints));
  context.model_version = "test-1";
  return context;
}

Motion SmallMotion(int frames, int people) {
  Motion m;
  m.class_id = 0;
  m.seed = 7;
  m.index = 3;
  m.num_people = people;
  m.num_frames = frames;
  m.fps = 7.5f;
  m.joints.assign(frames * people * kMuglNumJoints * 3, 0.5f);
  m.trajectory.assign(frames * people * 3, 0.25f);
  m.rotations.assign(frames * people * kMuglNumJoints * 4, 0.0f);
  for (size_t i = 0; i < m.rotations.size(); i += 4) m.rotations[i] = 1;
  return m;
}

TEST(ExportFormatTest, ParsesNamesAndRefusesOthers) {
  EXPECT_EQ(*ParseExportFormat("json"), ExportFormat::kJson);
  EXPECT_EQ(*ParseExportFormat(" NPY "), ExportFormat::kNpy);
  EXPECT_EQ(*ParseExportFormat("npz"), ExportFormat::kNpy);
  EXPECT_EQ(*ParseExportFormat("Bvh"), ExportFormat::kBvh);
  EXPECT_EQ(*ParseExportFormat("html"), ExportFormat::kHtml);
  EXPECT_EQ(*ParseExportFormat("glTF"), ExportFormat::kGltf);
  EXPECT_EQ(*ParseExportFormat("glb"), ExportFormat::kGlb);
  absl::StatusOr<ExportFormat> bad = ParseExportFormat("fbx");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(
      bad.status().message().find("json, npy, bvh, html, gltf, glb or smplx"),
      std::string::npos);
  for (ExportFormat f :
       {ExportFormat::kJson, ExportFormat::kNpy, ExportFormat::kBvh,
        ExportFormat::kHtml, ExportFormat::kGltf, ExportFormat::kGlb,
        ExportFormat::kSmplx}) {
    EXPECT_EQ(*ParseExportFormat(ExportFormatName(f)), f);
  }
  EXPECT_EQ(ExportFileExtension(ExportFormat::kNpy), ".npz");
  EXPECT_EQ(ExportFileExtension(ExportFormat::kBvh), ".bvh");
  EXPECT_EQ(ExportFileExtension(ExportFormat::kGltf), ".gltf");
  EXPECT_EQ(ExportFileExtension(ExportFormat::kGlb), ".glb");
  EXPECT_EQ(ExportMediaType(ExportFormat::kGltf), "model/gltf+json");
  EXPECT_EQ(ExportMediaType(ExportFormat::kGlb), "model/gltf-binary");
}

TEST(JointNamesTest, TwentyFourInSmplxOrder) {
  const std::vector<std::string>& names = MuglJointNames();
  ASSERT_EQ(names.size(), static_cast<size_t>(kMuglNumJoints));
  EXPECT_EQ(names[0], "pelvis");
  EXPECT_EQ(names[9], "spine3");
  EXPECT_EQ(names[15], "head");
  EXPECT_EQ(names[21], "right_wrist");
  EXPECT_EQ(names[23], "left_eye");
  // Left and right joints hang off parents of the same side (or the spine).
  for (int j = 1; j < kMuglNumJoints; ++j) {
    const std::string& parent = names[kMuglParents[j]];
    if (names[j].rfind("left_", 0) == 0 && parent.rfind("right_", 0) == 0) {
      ADD_FAILURE() << names[j] << " under " << parent;
    }
  }
}

TEST(FileStemTest, SanitisesClassNames) {
  EXPECT_EQ(SanitizeFileName("Hugging other person"), "hugging_other_person");
  EXPECT_EQ(SanitizeFileName("put on a hat/cap"), "put_on_a_hat_cap");
  EXPECT_EQ(SanitizeFileName("  --a  b--  "), "a_b");
  EXPECT_EQ(SanitizeFileName("caf\xc3\xa9 2"), "caf_2");
  EXPECT_EQ(SanitizeFileName("!!!"), "");
  EXPECT_EQ(SanitizeFileName("../../etc/passwd"), "etc_passwd");
}

TEST(FileStemTest, MotionAndArchiveStems) {
  const ExportContext context = SmallContext();
  Motion m = SmallMotion(1, 1);
  EXPECT_EQ(MotionFileStem(m, context), "hugging_other_person_seed7_0003");
  m.class_id = 1;
  m.index = 12345;
  EXPECT_EQ(MotionFileStem(m, context), "put_on_a_hat_cap_seed7_12345");
  m.class_id = 2;  // sanitises to nothing
  EXPECT_EQ(MotionFileStem(m, context), "class_2_seed7_12345");
  m.class_id = 99;  // no such class
  m.index = -4;
  EXPECT_EQ(MotionFileStem(m, context), "class_99_seed7_m0004");

  std::vector<Motion> motions(3, SmallMotion(1, 1));
  for (int i = 0; i < 3; ++i) motions[i].index = 4 + i;
  EXPECT_EQ(ArchiveFileStem(motions, context),
            "hugging_other_person_seed7_0004-0006");
  EXPECT_EQ(ArchiveFileStem({motions.data(), 1}, context),
            "hugging_other_person_seed7_0004");
  motions[1].seed = 8;
  EXPECT_EQ(ArchiveFileStem(motions, context),
            "motions_3_hugging_other_person_seed7_0004");
  EXPECT_EQ(ArchiveFileStem({}, context), "motions_0");
}

TEST(ExportContextTest, FromManifestAndValidation) {
  Manifest manifest;
  manifest.model_version = "v";
  manifest.class_names = {"a", "b"};
  manifest.rest_pose = SmallContext().skeleton.rest_pose;
  manifest.parents.assign(kMuglParents, kMuglParents + kMuglNumJoints);
  absl::StatusOr<ExportContext> context = ExportContextFromManifest(manifest);
  ASSERT_TRUE(context.ok()) << context.status();
  EXPECT_EQ(context->class_names, manifest.class_names);
  EXPECT_EQ(context->joint_names, MuglJointNames());
  EXPECT_EQ(context->model_version, "v");
  EXPECT_TRUE(ValidateExportContext(*context).ok());
  EXPECT_EQ(ClassNameOf(1, *context), "b");
  EXPECT_EQ(ClassNameOf(2, *context), "class_2");
  EXPECT_EQ(ClassNameOf(-1, *context), "class_-1");

  manifest.parents.pop_back();
  EXPECT_FALSE(ExportContextFromManifest(manifest).ok());

  ExportContext bad = *context;
  bad.joint_names[3] = "spine 1";
  EXPECT_EQ(ValidateExportContext(bad).code(),
            absl::StatusCode::kInvalidArgument);
  bad = *context;
  bad.joint_names[3] = bad.joint_names[4];
  EXPECT_FALSE(ValidateExportContext(bad).ok());
  bad = *context;
  bad.joint_names.pop_back();
  EXPECT_FALSE(ValidateExportContext(bad).ok());
  bad = *context;
  bad.skeleton.offsets[5] += 1;
  EXPECT_FALSE(ValidateExportContext(bad).ok());
  bad = ExportContext{};
  EXPECT_FALSE(ValidateExportContext(bad).ok());
}

TEST(MotionCheckTest, RefusesInconsistentMotions) {
  const ExportContext context = SmallContext();
  EXPECT_TRUE(ValidateMotionForExport(SmallMotion(5, 2), context).ok());
  EXPECT_TRUE(ValidateMotionForExport(SmallMotion(0, 1), context).ok());
  Motion no_rotations = SmallMotion(5, 2);
  no_rotations.rotations.clear();
  EXPECT_TRUE(ValidateMotionForExport(no_rotations, context).ok());

  std::vector<Motion> bad(8, SmallMotion(5, 2));
  bad[0].joints.pop_back();
  bad[1].trajectory.push_back(0);
  bad[2].rotations.resize(8);
  bad[3].num_people = 0;
  bad[4].fps = 0;
  bad[5].joints[17] = std::numeric_limits<float>::quiet_NaN();
  bad[6].rotations[2] = std::numeric_limits<float>::infinity();
  bad[7].num_frames = -1;
  for (size_t i = 0; i < bad.size(); ++i) {
    EXPECT_EQ(ValidateMotionForExport(bad[i], context).code(),
              absl::StatusCode::kInvalidArgument)
        << i;
  }
  EXPECT_NE(
      ValidateMotionForExport(bad[5], context).message().find("joints[17]"),
      std::string::npos);
}

TEST(HtmlEscapeTest, EscapesMarkup) {
  EXPECT_EQ(HtmlEscape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
}

}  // namespace
}  // namespace mugl
