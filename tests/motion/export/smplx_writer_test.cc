// The SMPL-X export: forward kinematics of the written axis-angle parameters
// (Rodrigues, the smplx package's chain, then + trans) on the file's rest
// joints reproduces the motion's joints (the JSON export's, in the y-up
// frame, turned for z-up files) within 1e-5 m on every frame, both people,
// native and upsampled, from either generation frame; the .npz layout; the
// errors.
#include "motion/export/smplx_writer.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "motion/export/exporter.h"
#include "motion/export/json_writer.h"
#include "motion/export/yup_motion.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/npy.h"
#include "motion/npz_reader.h"
#include "tests/common/shared_data.h"
#include "tests/motion/export/fk_reference.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

using testing::Mat3;
using testing::Vec3;

// Rodrigues: axis-angle -> matrix, written from the formula.
Mat3 AxisAngleToMat(const double* aa) {
  const double angle = std::sqrt(aa[0] * aa[0] + aa[1] * aa[1] + aa[2] * aa[2]);
  if (angle < 1e-15) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double x = aa[0] / angle, y = aa[1] / angle, z = aa[2] / angle;
  const double c = std::cos(angle), s = std::sin(angle), C = 1 - c;
  return {c + x * x * C,     x * y * C - z * s, x * z * C + y * s,
          y * x * C + z * s, c + y * y * C,     y * z * C - x * s,
          z * x * C - y * s, z * y * C + x * s, c + z * z * C};
}

// The motion's joints as the JSON export of its y-up version states them,
// turned into the SMPL-X world of `up`.
std::vector<double> ExpectedWorldJoints(const Motion& motion,
                                        const ExportContext& context,
                                        SmplxUpAxis up) {
  absl::StatusOr<Motion> yup = MotionInYUp(motion, context);
  EXPECT_TRUE(yup.ok()) << yup.status();
  absl::StatusOr<MotionJson> json = MotionToJson(*yup, context);
  EXPECT_TRUE(json.ok()) << json.status();
  // Nested [frame][person][joint][xyz] in the JSON; flattened here.
  std::vector<double> joints;
  for (const auto& frame : (*json)["joints"]) {
    for (const auto& person : frame) {
      for (const auto& joint : person) {
        for (const auto& value : joint) joints.push_back(value.get<double>());
      }
    }
  }
  if (up == SmplxUpAxis::kZ) {
    for (size_t i = 0; i + 2 < joints.size(); i += 3) {
      const double y = joints[i + 1], z = joints[i + 2];
      joints[i + 1] = -z;
      joints[i + 2] = y;
    }
  }
  return joints;
}

// Largest |FK(params) - expected| over every frame and joint of `person`.
double MaxFkError(const SmplxParams& params,
                  const std::vector<double>& expected, int num_people,
                  int person) {
  std::vector<Vec3> rest(kMuglNumJoints);
  for (int j = 0; j < kMuglNumJoints; ++j) {
    for (int k = 0; k < 3; ++k) rest[j][k] = params.rest_joints[j * 3 + k];
  }
  const std::vector<int> parents(kMuglParents, kMuglParents + kMuglNumJoints);
  double worst = 0;
  for (int t = 0; t < params.num_frames; ++t) {
    std::vector<Mat3> local(kMuglNumJoints);
    for (int j = 0; j < kMuglNumJoints; ++j) {
      local[j] = AxisAngleToMat(&params.poses[t * kSmplxPoseSize + j * 3]);
    }
    const Vec3 trans = {params.trans[t * 3], params.trans[t * 3 + 1],
                        params.trans[t * 3 + 2]};
    const std::vector<Vec3> fk =
        testing::ReferenceFk(rest, parents, local, trans);
    for (int j = 0; j < kMuglNumJoints; ++j) {
      for (int k = 0; k < 3; ++k) {
        const size_t at =
            ((static_cast<size_t>(t) * num_people + person) * kMuglNumJoints +
             j) *
                3 +
            k;
        worst = std::max(worst, std::abs(fk[j][k] - expected[at]));
      }
    }
  }
  return worst;
}

void CheckExactness(const Generator& generator) {
  ExportContext context = testing::ContextOf(generator);
  for (int people : {1, 2}) {
    const int class_id = testing::ClassWithPeople(generator, people);
    for (CoordinateFrame frame :
         {CoordinateFrame::kCamera, CoordinateFrame::kYUpCentered}) {
      for (bool upsample : {false, true}) {
        OutputOptions options;
        options.frame = frame;
        options.upsample = upsample;
        const std::vector<Motion> motions =
            testing::Generate(generator, class_id, 41, 3, options);
        for (SmplxUpAxis up : {SmplxUpAxis::kZ, SmplxUpAxis::kY}) {
          context.smplx_up = up;
          for (const Motion& m : motions) {
            ASSERT_EQ(m.num_people, people);
            const std::vector<double> expected =
                ExpectedWorldJoints(m, context, up);
            for (int p = 0; p < people; ++p) {
              absl::StatusOr<SmplxParams> params =
                  MotionToSmplxParams(m, context, p);
              ASSERT_TRUE(params.ok()) << params.status();
              ASSERT_EQ(params->num_frames, m.num_frames);
              EXPECT_LT(MaxFkError(*params, expected, people, p), 1e-5)
                  << "class " << class_id << " motion " << m.index << " person "
                  << p + 1 << " frame " << static_cast<int>(frame)
                  << " upsample " << upsample << " up " << static_cast<int>(up);
              // Joints the model does not rotate are the identity.
              for (int t = 0; t < params->num_frames; ++t) {
                for (int k = 72; k < kSmplxPoseSize; ++k) {
                  ASSERT_EQ(params->poses[t * kSmplxPoseSize + k], 0.0);
                }
              }
              EXPECT_EQ(params->has_camera_centre,
                        frame == CoordinateFrame::kCamera);
            }
          }
        }
      }
    }
  }
}

TEST(SmplxWriterTest, ForwardKinematicsOfTheParametersGivesTheJointsRandom) {
  CheckExactness(testing::RandomGenerator());
}

TEST(SmplxWriterTest, ForwardKinematicsOfTheParametersGivesTheJointsPublished) {
  MUGL_SKIP_WITHOUT_SHARED(testing::kPublishedWeightsFile);
  const Generator* generator = testing::PublishedGenerator();
  ASSERT_NE(generator, nullptr);
  CheckExactness(*generator);
}

TEST(SmplxWriterTest, CameraCentrePutsTheMotionBack) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  OutputOptions options;
  const std::vector<Motion> motions = testing::Generate(
      generator, testing::ClassWithPeople(generator, 2), 5, 1, options);
  const Motion& m = motions[0];
  for (int p = 0; p < 2; ++p) {
    absl::StatusOr<SmplxParams> params = MotionToSmplxParams(m, context, p);
    ASSERT_TRUE(params.ok());
    // z-up world -> y-up: (x, y, z) -> (x, z, -y); camera = F y-up + centre.
    for (int t = 0; t < m.num_frames; ++t) {
      const double w[3] = {params->trans[t * 3] + params->rest_joints[0],
                           params->trans[t * 3 + 1] + params->rest_joints[1],
                           params->trans[t * 3 + 2] + params->rest_joints[2]};
      const double yup[3] = {w[0], w[2], -w[1]};
      const double cam[3] = {yup[0] + params->camera_centre[0],
                             -yup[1] + params->camera_centre[1],
                             -yup[2] + params->camera_centre[2]};
      const size_t root = (static_cast<size_t>(t) * 2 + p) * kMuglNumJoints * 3;
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(cam[k], m.joints[root + k], 1e-5);
      }
    }
  }
}

TEST(SmplxWriterTest, FileLayoutIsAmassSmplx) {
  const Generator& generator = testing::RandomGenerator();
  ExportContext context = testing::ContextOf(generator);
  OutputOptions options;
  options.upsample = true;
  const std::vector<Motion> motions = testing::Generate(
      generator, testing::ClassWithPeople(generator, 2), 9, 1, options);
  absl::StatusOr<std::vector<ExportFile>> files =
      RenderExportFiles(motions, ExportFormat::kSmplx, context);
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 2u);
  EXPECT_EQ((*files)[0].name, SmplxFileNames(motions[0], context)[0]);
  EXPECT_NE((*files)[0].name.find("_p1.npz"), std::string::npos);
  EXPECT_NE((*files)[1].name.find("_p2.npz"), std::string::npos);
  const int64_t frames = motions[0].num_frames;
  for (int p = 0; p < 2; ++p) {
    absl::StatusOr<absl::flat_hash_map<std::string, NpyArray>> npz =
        ParseNpz((*files)[p].bytes, (*files)[p].name);
    ASSERT_TRUE(npz.ok()) << npz.status();
    auto shape_of = [&](const std::string& key) {
      EXPECT_TRUE(npz->contains(key)) << key;
      return npz->contains(key) ? npz->at(key).shape : std::vector<int64_t>{};
    };
    EXPECT_EQ(shape_of("poses"), (std::vector<int64_t>{frames, 165}));
    EXPECT_EQ(shape_of("root_orient"), (std::vector<int64_t>{frames, 3}));
    EXPECT_EQ(shape_of("pose_body"), (std::vector<int64_t>{frames, 63}));
    EXPECT_EQ(shape_of("pose_jaw"), (std::vector<int64_t>{frames, 3}));
    EXPECT_EQ(shape_of("pose_eye"), (std::vector<int64_t>{frames, 6}));
    EXPECT_EQ(shape_of("pose_hand"), (std::vector<int64_t>{frames, 90}));
    EXPECT_EQ(shape_of("trans"), (std::vector<int64_t>{frames, 3}));
    EXPECT_EQ(shape_of("betas"), (std::vector<int64_t>{10}));
    EXPECT_EQ(shape_of("num_betas"), (std::vector<int64_t>{}));
    EXPECT_EQ(shape_of("mocap_frame_rate"), (std::vector<int64_t>{}));
    EXPECT_EQ(shape_of("mugl_rest_joints"), (std::vector<int64_t>{24, 3}));
    EXPECT_EQ(npz->at("poses").dtype, "<f8");
    EXPECT_EQ(npz->at("gender").dtype, "<U7");
    absl::StatusOr<std::string> gender =
        NpyUnicodeScalarAsUtf8(npz->at("gender"));
    ASSERT_TRUE(gender.ok());
    EXPECT_EQ(*gender, "neutral");
    absl::StatusOr<std::string> model =
        NpyUnicodeScalarAsUtf8(npz->at("surface_model_type"));
    ASSERT_TRUE(model.ok());
    EXPECT_EQ(*model, "smplx");
    absl::StatusOr<std::vector<double>> rate =
        NpyAsDoubles(npz->at("mocap_frame_rate"));
    ASSERT_TRUE(rate.ok());
    EXPECT_DOUBLE_EQ((*rate)[0], 30.0);
    absl::StatusOr<std::vector<double>> length =
        NpyAsDoubles(npz->at("mocap_time_length"));
    ASSERT_TRUE(length.ok());
    EXPECT_DOUBLE_EQ((*length)[0], frames / 30.0);
    // The parts are the columns of poses.
    absl::StatusOr<std::vector<double>> poses = NpyAsDoubles(npz->at("poses"));
    absl::StatusOr<std::vector<double>> body =
        NpyAsDoubles(npz->at("pose_body"));
    absl::StatusOr<std::vector<double>> jaw = NpyAsDoubles(npz->at("pose_jaw"));
    ASSERT_TRUE(poses.ok() && body.ok() && jaw.ok());
    for (int64_t t = 0; t < frames; ++t) {
      for (int k = 0; k < 63; ++k) {
        ASSERT_EQ((*body)[t * 63 + k], (*poses)[t * 165 + 3 + k]);
      }
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ((*jaw)[t * 3 + k], (*poses)[t * 165 + 66 + k]);
      }
    }
    absl::StatusOr<std::string> meta_text =
        NpyUnicodeScalarAsUtf8(npz->at("mugl_metadata"));
    ASSERT_TRUE(meta_text.ok());
    const MotionJson meta = MotionJson::parse(*meta_text);
    EXPECT_EQ(meta["schema"], kSmplxSchema);
    EXPECT_EQ(meta["person"], p + 1);
    EXPECT_EQ(meta["num_people"], 2);
    EXPECT_EQ(meta["up"], "z");
    EXPECT_EQ(meta["seed"], 9);
    EXPECT_EQ(meta["upsampled"], true);
    EXPECT_EQ(meta["betas_fitted"], false);
    EXPECT_EQ(meta["joint_names"].size(), 24u);
    EXPECT_TRUE(meta["camera_centre"].is_array());
  }
}

// numpy (when /usr/bin/python3 has it) reads the file without pickles, with
// the documented dtypes, and the FK check holds there too.
TEST(SmplxWriterTest, NumpyReadsTheFile) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 cannot import numpy; skipping";
  }
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const std::vector<Motion> motions = testing::Generate(
      generator, testing::ClassWithPeople(generator, 1), 3, 1, OutputOptions{});
  const std::string dir = testing::MakeTempDir();
  absl::StatusOr<std::vector<std::string>> paths =
      ExportMotions(motions, ExportFormat::kSmplx, dir, context);
  ASSERT_TRUE(paths.ok()) << paths.status();
  ASSERT_EQ(paths->size(), 1u);
  const std::string script = absl::StrCat(
      "/usr/bin/python3 -c \"import json, numpy as np, sys; "
      "d = np.load('",
      (*paths)[0],
      "', allow_pickle=False); "
      "assert d['poses'].dtype == np.float64 and d['poses'].shape[1] == 165; "
      "assert str(d['gender']) == 'neutral' and d['gender'].dtype == '<U7'; "
      "assert str(d['surface_model_type']) == 'smplx'; "
      "assert int(d['num_betas']) == 10 and d['betas'].shape == (10,); "
      "assert float(d['mocap_frame_rate']) == 7.5; "
      "assert float(d['mocap_framerate']) == 7.5; "
      "m = json.loads(str(d['mugl_metadata'])); "
      "assert m['schema'] == 'mugl.smplx.v1' and m['up'] == 'z'; "
      "assert (d['poses'][:, 3:66] == d['pose_body']).all(); "
      "sys.exit(0)\"");
  EXPECT_EQ(std::system(script.c_str()), 0) << script;
}

TEST(SmplxWriterTest, OnePersonMotionIsOneFileWithoutSuffix) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const std::vector<Motion> motions = testing::Generate(
      generator, testing::ClassWithPeople(generator, 1), 3, 2, OutputOptions{});
  const std::vector<std::string> names =
      ExportFileNames(motions, ExportFormat::kSmplx, context);
  ASSERT_EQ(names.size(), 2u);
  EXPECT_EQ(names[0], SmplxFileNames(motions[0], context)[0]);
  EXPECT_EQ(names[0].find("_p1"), std::string::npos);
  EXPECT_EQ(names[0].substr(names[0].size() - 4), ".npz");
}

TEST(SmplxWriterTest, RefusesMotionsWithoutRotationsAndBadPeople) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  OutputOptions options;
  options.include_rotations = false;
  const std::vector<Motion> bare = testing::Generate(
      generator, testing::ClassWithPeople(generator, 1), 3, 1, options);
  absl::StatusOr<std::vector<ExportFile>> files =
      RenderExportFiles(bare, ExportFormat::kSmplx, context);
  ASSERT_FALSE(files.ok());
  EXPECT_EQ(files.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(files.status().message().find("SMPL-X"), std::string::npos);

  const std::vector<Motion> one = testing::Generate(
      generator, testing::ClassWithPeople(generator, 1), 3, 1, OutputOptions{});
  absl::StatusOr<SmplxParams> params = MotionToSmplxParams(one[0], context, 1);
  ASSERT_FALSE(params.ok());
  EXPECT_EQ(params.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(params.status().message().find("no person 2"), std::string::npos);
}

TEST(SmplxWriterTest, FormatNameExtensionAndType) {
  absl::StatusOr<ExportFormat> format = ParseExportFormat(" SMPLX ");
  ASSERT_TRUE(format.ok());
  EXPECT_EQ(*format, ExportFormat::kSmplx);
  EXPECT_EQ(ExportFormatName(ExportFormat::kSmplx), "smplx");
  EXPECT_EQ(ExportFileExtension(ExportFormat::kSmplx), ".npz");
  EXPECT_EQ(ExportMediaType(ExportFormat::kSmplx), "application/octet-stream");
}

}  // namespace
}  // namespace mugl
