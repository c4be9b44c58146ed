// One SMPL-X motion file: what is read (AMASS's keys and ours), the joints
// kept, and each refusal naming the file and the key.
#include "train/smplx_motion_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "motion/npy.h"
#include "tests/train/smplx_test_files.h"

namespace mugl {
namespace {

using ::testing::HasSubstr;
using Keys = std::vector<std::pair<std::string, std::string>>;
using smplx_test::NpyDoubles;
using smplx_test::NpyStringScalar;

// An AMASS-like file of T frames: poses (T, width) with element
// (t, i) = 0.001 * (t * width + i), trans, betas, the frame rate.
Keys AmassKeys(int frames, int width, double fps = 120.0,
               const std::string& rate_key = "mocap_frame_rate") {
  std::vector<double> poses(static_cast<size_t>(frames) * width);
  for (size_t i = 0; i < poses.size(); ++i) poses[i] = 0.001 * i;
  std::vector<double> trans(static_cast<size_t>(frames) * 3, 0.5);
  return {{"poses", NpyDoubles({frames, width}, poses)},
          {"trans", NpyDoubles({frames, 3}, trans)},
          {"betas", NpyDoubles({16}, std::vector<double>(16, 0.1))},
          {rate_key, NpyDoubles({}, {fps})},
          {"gender", NpyStringScalar("neutral")}};
}

absl::StatusOr<SmplxMotionFile> Parse(const Keys& keys) {
  absl::StatusOr<std::string> bytes = SerializeNpz(keys);
  EXPECT_TRUE(bytes.ok()) << bytes.status();
  return ParseSmplxMotionFile(*bytes, "walk.npz");
}

Keys Replace(Keys keys, const std::string& name, std::string bytes) {
  for (auto& [key, value] : keys) {
    if (key == name) {
      value = std::move(bytes);
      return keys;
    }
  }
  keys.push_back({name, std::move(bytes)});
  return keys;
}

Keys Drop(Keys keys, const std::string& name) {
  Keys out;
  for (auto& kv : keys)
    if (kv.first != name) out.push_back(kv);
  return out;
}

TEST(SmplxMotionFileTest, ReadsTheFirst24JointsOfAnAmassFile) {
  absl::StatusOr<SmplxMotionFile> file = Parse(AmassKeys(5, 165));
  ASSERT_TRUE(file.ok()) << file.status();
  EXPECT_EQ(file->source, "walk.npz");
  EXPECT_EQ(file->num_frames, 5);
  EXPECT_EQ(file->fps, 120.0);
  ASSERT_EQ(file->pose.size(), 5u * 24 * 3);
  for (int t = 0; t < 5; ++t) {
    for (int i = 0; i < 72; ++i) {
      EXPECT_DOUBLE_EQ(file->pose[t * 72 + i], 0.001 * (t * 165 + i));
    }
  }
  EXPECT_EQ(file->betas.size(), 16u);
  EXPECT_TRUE(file->rest_joints.empty());
  EXPECT_FALSE(file->up.has_value());
  EXPECT_FALSE(file->camera_centre.has_value());
  EXPECT_EQ(file->person, 0);

  // mocframerate (some AMASS releases) is accepted.
  for (const char* key : {"mocframerate", "mocap_framerate"}) {
    Keys old = AmassKeys(3, 165, 60.0, key);
    EXPECT_EQ(Parse(old)->fps, 60.0) << key;
  }
}

TEST(SmplxMotionFileTest, BodyOnlyAndSmplhFilesHaveNoJawOrEyes) {
  for (int width : {66, 156}) {
    absl::StatusOr<SmplxMotionFile> file = Parse(AmassKeys(2, width));
    ASSERT_TRUE(file.ok()) << file.status();
    for (int i = 66; i < 72; ++i) EXPECT_EQ(file->pose[72 + i], 0.0) << width;
    EXPECT_DOUBLE_EQ(file->pose[72 + 65], 0.001 * (width + 65));
  }
  Keys smplh = Replace(AmassKeys(2, 165), "surface_model_type",
                       NpyStringScalar("smplh"));
  EXPECT_EQ(Parse(smplh)->pose[70], 0.0);
  EXPECT_NE(Parse(AmassKeys(2, 165))->pose[70], 0.0);
}

TEST(SmplxMotionFileTest, ReadsOurMetadata) {
  Keys keys = AmassKeys(4, 165, 7.5);
  keys.push_back(
      {"mugl_rest_joints", NpyDoubles({24, 3}, std::vector<double>(72, 0.25))});
  keys.push_back({"mocap_time_length", NpyDoubles({}, {4 / 7.5})});
  keys.push_back(
      {"mugl_metadata",
       NpyStringScalar("{\"schema\": \"mugl.smplx.v1\", \"up\": \"y\", "
                       "\"fps\": 7.5, \"num_frames\": 4, \"person\": 2, "
                       "\"camera_centre\": [0.1, -0.2, 2.5], \"seed\": 7}")});
  absl::StatusOr<SmplxMotionFile> file = Parse(keys);
  ASSERT_TRUE(file.ok()) << file.status();
  EXPECT_EQ(file->rest_joints, std::vector<double>(72, 0.25));
  EXPECT_EQ(file->up, SmplxFileUp::kY);
  EXPECT_EQ(file->person, 2);
  ASSERT_TRUE(file->camera_centre.has_value());
  EXPECT_EQ((*file->camera_centre)[0], 0.1);
  EXPECT_EQ((*file->camera_centre)[1], -0.2);
  EXPECT_EQ((*file->camera_centre)[2], 2.5);
}

TEST(SmplxMotionFileTest, RefusesBadFilesNamingTheKey) {
  const Keys good = AmassKeys(4, 165, 30.0);
  std::vector<double> nan_poses(4 * 165, 0.0);
  nan_poses[2 * 165 + 7] = std::numeric_limits<double>::quiet_NaN();
  auto meta = [&](const std::string& json) {
    return Replace(good, "mugl_metadata", NpyStringScalar(json));
  };
  struct Case {
    Keys keys;
    std::string message;
  };
  const Case cases[] = {
      {Drop(good, "poses"), "key 'poses': missing"},
      {Drop(good, "trans"), "key 'trans': missing"},
      {Drop(good, "mocap_frame_rate"), "key 'mocap_frame_rate': missing"},
      {Replace(good, "poses", NpyDoubles({4, 63}, std::vector<double>(252))),
       "63 numbers a frame do not fit"},
      {Replace(good, "poses", NpyDoubles({4, 100}, std::vector<double>(400))),
       "100 numbers a frame"},
      {Replace(good, "poses", NpyDoubles({660}, std::vector<double>(660))),
       "key 'poses': shape (660,)"},
      {Replace(good, "poses", NpyDoubles({0, 165}, {})), "0 frames"},
      {Replace(good, "poses", NpyDoubles({4, 165}, nan_poses)),
       "key 'poses': frame 2: NaN or infinity at element 7"},
      {Replace(good, "poses", NpyStringScalar("nope")),
       "key 'poses': shape ()"},
      {Replace(good, "mocap_frame_rate", NpyStringScalar("30")),
       "key 'mocap_frame_rate': dtype <U2 is not numeric"},
      {Replace(good, "trans", NpyDoubles({3, 3}, std::vector<double>(9))),
       "key 'trans': shape (3, 3), expected (4, 3)"},
      {Replace(good, "mocap_frame_rate", NpyDoubles({}, {0.0})),
       "frame rate 0 is not in"},
      {Replace(good, "mocap_frame_rate", NpyDoubles({2}, {30, 30})),
       "is not a scalar"},
      {Replace(good, "betas", NpyDoubles({2, 5}, std::vector<double>(10))),
       "key 'betas': shape (2, 5)"},
      {Replace(good, "mugl_rest_joints",
               NpyDoubles({22, 3}, std::vector<double>(66))),
       "key 'mugl_rest_joints': shape (22, 3), expected (24, 3)"},
      {Replace(good, "mocap_time_length", NpyDoubles({}, {10.0})),
       "key 'mocap_time_length'"},
      {meta("[1, 2]"), "not a JSON object"},
      {meta("{oops"), "key 'mugl_metadata': not JSON"},
      {meta("{\"schema\": \"mugl.smplx.v2\"}"), "is not \"mugl.smplx.v1\""},
      {meta("{\"fps\": 7.5}"), "fps 7.5 is not the file's frame rate 30"},
      {meta("{\"num_frames\": 5}"), "num_frames 5 is not the file's 4"},
      {meta("{\"up\": \"x\"}"), "neither \"z\" nor \"y\""},
      {meta("{\"person\": 3}"), "person 3 is not 1 or 2"},
      {meta("{\"camera_centre\": [1, 2]}"), "camera_centre is not three"},
      {meta(std::string(40, '[') + std::string(40, ']')), "nested deeper"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<SmplxMotionFile> file = Parse(c.keys);
    ASSERT_FALSE(file.ok()) << c.message;
    EXPECT_THAT(file.status().message(), HasSubstr("walk.npz"));
    EXPECT_THAT(file.status().message(), HasSubstr(c.message));
  }
  EXPECT_FALSE(ParseSmplxMotionFile("not a zip", "x.npz").ok());
  EXPECT_EQ(ReadSmplxMotionFile("/nonexistent/x.npz").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace mugl
