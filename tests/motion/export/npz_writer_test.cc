// The NPY export: an archive read back with a zip reader written here (stored
// entries, CRCs checked with zlib) and the project's .npy parser; every array
// name, dtype, shape and value as documented.
#include "motion/export/npz_writer.h"

#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "motion/export/export_context.h"
#include "motion/export/exporter.h"
#include "motion/frame.h"
#include "motion/motion.h"
#include "motion/npy.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

uint32_t Le(const std::string& bytes, size_t at, int width) {
  uint32_t v = 0;
  for (int i = width - 1; i >= 0; --i) {
    v = (v << 8) | static_cast<unsigned char>(bytes.at(at + i));
  }
  return v;
}

// name -> contents of every entry of a stored (uncompressed) zip archive, in
// order; fails the test on anything unexpected.
std::vector<std::pair<std::string, std::string>> ReadStoredZip(
    const std::string& bytes) {
  std::vector<std::pair<std::string, std::string>> entries;
  size_t at = 0;
  while (at + 4 <= bytes.size() && Le(bytes, at, 4) == 0x04034b50) {
    const uint32_t method = Le(bytes, at + 8, 2);
    const uint32_t crc = Le(bytes, at + 14, 4);
    const uint32_t compressed = Le(bytes, at + 18, 4);
    const uint32_t size = Le(bytes, at + 22, 4);
    const uint32_t name_len = Le(bytes, at + 26, 2);
    const uint32_t extra_len = Le(bytes, at + 28, 2);
    EXPECT_EQ(method, 0u);
    EXPECT_EQ(compressed, size);
    const std::string name = bytes.substr(at + 30, name_len);
    const size_t data = at + 30 + name_len + extra_len;
    if (data + size > bytes.size()) {
      ADD_FAILURE() << "entry " << name << " runs past the end";
      return entries;
    }
    const std::string contents = bytes.substr(data, size);
    EXPECT_EQ(crc32(0, reinterpret_cast<const Bytef*>(contents.data()),
                    static_cast<uInt>(contents.size())),
              crc)
        << name;
    entries.emplace_back(name, contents);
    at = data + size;
  }
  // Then the central directory, whose end record counts the entries.
  const size_t end = bytes.rfind(std::string("PK\x05\x06", 4));
  EXPECT_NE(end, std::string::npos);
  if (end != std::string::npos) {
    EXPECT_EQ(Le(bytes, end + 10, 2), entries.size());
  }
  return entries;
}

template <typename T>
std::vector<T> Values(const NpyArray& array) {
  std::vector<T> out(array.data.size() / sizeof(T));
  std::memcpy(out.data(), array.data.data(), out.size() * sizeof(T));
  return out;
}

TEST(NpzWriterTest, ArraysAsDocumented) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int two = testing::ClassWithPeople(generator, 2);
  std::vector<Motion> motions = testing::Generate(generator, two, 7, 3, {}, 5);
  // One without rotations: its _rotations array is left out.
  motions[1].rotations.clear();

  const std::string dir = testing::MakeTempDir();
  absl::StatusOr<std::vector<std::string>> paths =
      ExportMotions(motions, ExportFormat::kNpy, dir, context);
  ASSERT_TRUE(paths.ok()) << paths.status();
  ASSERT_EQ(paths->size(), 1u);
  EXPECT_EQ((*paths)[0],
            dir + "/class_0" + std::to_string(two) + "_seed7_0005-0007.npz");

  const auto entries = ReadStoredZip(testing::ReadFileOrEmpty((*paths)[0]));
  std::vector<std::string> names;
  std::map<std::string, NpyArray> arrays;
  for (const auto& [name, bytes] : entries) {
    names.push_back(name);
    absl::StatusOr<NpyArray> array = ParseNpy(bytes);
    ASSERT_TRUE(array.ok()) << name << ": " << array.status();
    arrays[name.substr(0, name.size() - 4)] = *array;
  }
  const std::vector<std::string> want_names = {"metadata.npy",
                                               "parents.npy",
                                               "rest_pose.npy",
                                               "class_id.npy",
                                               "seed.npy",
                                               "index.npy",
                                               "num_people.npy",
                                               "num_frames.npy",
                                               "fps.npy",
                                               "motion_0000_joints.npy",
                                               "motion_0000_trajectory.npy",
                                               "motion_0000_rotations.npy",
                                               "motion_0001_joints.npy",
                                               "motion_0001_trajectory.npy",
                                               "motion_0002_joints.npy",
                                               "motion_0002_trajectory.npy",
                                               "motion_0002_rotations.npy"};
  EXPECT_EQ(names, want_names);

  const NpyArray& meta_array = arrays["metadata"];
  EXPECT_EQ(meta_array.dtype, "|u1");
  const nlohmann::json meta = nlohmann::json::parse(
      std::string(meta_array.data.begin(), meta_array.data.end()));
  EXPECT_EQ(meta["schema"], "mugl.npz.v1");
  EXPECT_EQ(meta["model_version"], "random-export-test");
  EXPECT_EQ(meta["frame"], "camera");
  EXPECT_EQ(meta["joint_names"].size(), 24u);
  ASSERT_EQ(meta["motions"].size(), 3u);
  EXPECT_EQ(meta["motions"][1]["key"], "motion_0001");
  EXPECT_EQ(meta["motions"][1]["index"], 6);
  EXPECT_EQ(meta["motions"][1]["has_rotations"], false);
  EXPECT_EQ(meta["motions"][2]["class_name"], context.class_names[two]);

  EXPECT_EQ(arrays["parents"].dtype, "<i4");
  EXPECT_EQ(arrays["parents"].shape, (std::vector<int64_t>{24}));
  EXPECT_EQ(Values<int32_t>(arrays["parents"]),
            std::vector<int32_t>(context.skeleton.parents.begin(),
                                 context.skeleton.parents.end()));
  EXPECT_EQ(arrays["rest_pose"].shape, (std::vector<int64_t>{24, 3}));
  EXPECT_EQ(Values<float>(arrays["rest_pose"]), context.skeleton.rest_pose);
  EXPECT_EQ(arrays["seed"].dtype, "<u8");
  EXPECT_EQ(Values<uint64_t>(arrays["seed"]), (std::vector<uint64_t>{7, 7, 7}));
  EXPECT_EQ(arrays["index"].dtype, "<i8");
  EXPECT_EQ(Values<int64_t>(arrays["index"]), (std::vector<int64_t>{5, 6, 7}));
  EXPECT_EQ(Values<int32_t>(arrays["class_id"]),
            (std::vector<int32_t>{two, two, two}));
  EXPECT_EQ(Values<int32_t>(arrays["num_people"]),
            (std::vector<int32_t>{2, 2, 2}));
  EXPECT_EQ(Values<float>(arrays["fps"]),
            (std::vector<float>{7.5f, 7.5f, 7.5f}));
  for (int i = 0; i < 3; ++i) {
    const Motion& m = motions[i];
    const std::string key = "motion_000" + std::to_string(i);
    EXPECT_EQ(Values<int32_t>(arrays["num_frames"])[i], m.num_frames);
    const NpyArray& joints = arrays[key + "_joints"];
    EXPECT_EQ(joints.dtype, "<f4");
    EXPECT_EQ(joints.shape, (std::vector<int64_t>{m.num_frames, 2, 24, 3}));
    EXPECT_EQ(Values<float>(joints), m.joints);
    const NpyArray& trajectory = arrays[key + "_trajectory"];
    EXPECT_EQ(trajectory.shape, (std::vector<int64_t>{m.num_frames, 2, 3}));
    EXPECT_EQ(Values<float>(trajectory), m.trajectory);
    if (i != 1) {
      const NpyArray& rotations = arrays[key + "_rotations"];
      EXPECT_EQ(rotations.shape,
                (std::vector<int64_t>{m.num_frames, 2, 24, 4}));
      EXPECT_EQ(Values<float>(rotations), m.rotations);
    }
  }
}

TEST(NpzWriterTest, YUpRestPoseAndMixedFramesRefused) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  OutputOptions yup;
  yup.frame = CoordinateFrame::kYUpCentered;
  std::vector<Motion> motions = testing::Generate(generator, 0, 2, 2, yup);
  auto entries = MotionsToNpzEntries(motions, context);
  ASSERT_TRUE(entries.ok()) << entries.status();
  ASSERT_EQ((*entries)[2].first, "rest_pose");
  absl::StatusOr<NpyArray> rest = ParseNpy((*entries)[2].second);
  ASSERT_TRUE(rest.ok());
  EXPECT_EQ(Values<float>(*rest), FlipSkeletonYUp(context.skeleton).rest_pose);

  motions[1].frame = CoordinateFrame::kCamera;
  EXPECT_EQ(MotionsToNpzEntries(motions, context).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ExportMotions(motions, ExportFormat::kNpy, testing::MakeTempDir(),
                          context)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

// numpy.load itself, when a python3 with numpy is installed (Debian's
// python3-numpy): every array's dtype, shape and sum as written.
std::string PythonWithNumpy() {
  for (const char* python : {"/usr/bin/python3", "python3"}) {
    const std::string probe =
        std::string(python) + " -c 'import numpy' > /dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return python;
  }
  return "";
}

TEST(NpzWriterTest, NumpyLoadsIt) {
  const std::string python = PythonWithNumpy();
  if (python.empty()) {
    GTEST_SKIP() << "no python3 with numpy (apt-get install python3-numpy)";
  }
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const std::vector<Motion> motions = testing::Generate(
      generator, testing::ClassWithPeople(generator, 2), 9, 2, {});
  const std::string dir = testing::MakeTempDir();
  auto paths = ExportMotions(motions, ExportFormat::kNpy, dir, context);
  ASSERT_TRUE(paths.ok()) << paths.status();
  const std::string script = dir + "/check.py";
  const std::string out = dir + "/out.json";
  {
    std::FILE* f = std::fopen(script.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(
        "import json, sys\n"
        "import numpy as np\n"
        "z = np.load(sys.argv[1])\n"
        "meta = json.loads(bytes(z['metadata']).decode('utf-8'))\n"
        "res = {'schema': meta['schema'], 'arrays': {}}\n"
        "for k in z.files:\n"
        "    a = z[k]\n"
        "    res['arrays'][k] = [a.dtype.str, list(a.shape),\n"
        "                        float(a.astype(np.float64).sum())]\n"
        "json.dump(res, open(sys.argv[2], 'w'))\n",
        f);
    std::fclose(f);
  }
  const std::string command =
      python + " '" + script + "' '" + (*paths)[0] + "' '" + out + "' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const nlohmann::json res =
      nlohmann::json::parse(testing::ReadFileOrEmpty(out), nullptr, false);
  ASSERT_TRUE(res.is_object());
  EXPECT_EQ(res["schema"], "mugl.npz.v1");
  const nlohmann::json& arrays = res["arrays"];
  EXPECT_EQ(arrays.size(), 9u + 3u * motions.size());
  for (size_t i = 0; i < motions.size(); ++i) {
    const Motion& m = motions[i];
    const std::string key = "motion_000" + std::to_string(i);
    const nlohmann::json& joints = arrays[key + "_joints"];
    EXPECT_EQ(joints[0], "<f4");
    EXPECT_EQ(joints[1], (std::vector<int64_t>{m.num_frames, 2, 24, 3}));
    double sum = 0;
    for (float v : m.joints) sum += v;
    EXPECT_NEAR(joints[2].get<double>(), sum, 1e-6 * (1 + std::abs(sum)));
    EXPECT_EQ(arrays[key + "_rotations"][1],
              (std::vector<int64_t>{m.num_frames, 2, 24, 4}));
    EXPECT_EQ(arrays[key + "_trajectory"][1],
              (std::vector<int64_t>{m.num_frames, 2, 3}));
  }
  EXPECT_EQ(arrays["seed"][0], "<u8");
  EXPECT_EQ(arrays["index"][0], "<i8");
  EXPECT_EQ(arrays["parents"][1], (std::vector<int64_t>{24}));
}

}  // namespace
}  // namespace mugl
