// ParseSmplxBodyModel on synthetic SMPL-X files (tests/motion/body/
// synthetic_body_model.h): every official layout variant is read, and every
// malformed input is refused naming the file and the key.
#include "motion/body/body_model.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "motion/npy.h"
#include "motion/npz_reader.h"
#include "tests/motion/body/synthetic_body_model.h"

namespace mugl {
namespace {

using ::mugl::testing::kSmplxParents;
using ::mugl::testing::SyntheticModelOptions;
using ::mugl::testing::SyntheticNpz;
using ::mugl::testing::SyntheticSmplxArrays;
using ::mugl::testing::SyntheticSmplxModelNpz;
using ::testing::HasSubstr;

using Arrays = std::vector<std::pair<std::string, std::string>>;

constexpr int kV = 300;

std::string F8(const std::vector<int64_t>& shape,
               const std::vector<double>& v) {
  return SerializeNpy("<f8", shape, v.data(), v.size() * sizeof(double));
}

// `arrays` with member `name` replaced by `npy` (or dropped if empty).
Arrays With(Arrays arrays, const std::string& name, const std::string& npy) {
  for (auto it = arrays.begin(); it != arrays.end(); ++it) {
    if (it->first == name) {
      if (npy.empty()) {
        arrays.erase(it);
      } else {
        it->second = npy;
      }
      return arrays;
    }
  }
  ADD_FAILURE() << "no member " << name;
  return arrays;
}

// A member's values as doubles.
std::vector<double> Values(const Arrays& arrays, const std::string& name) {
  for (const auto& [n, npy] : arrays) {
    if (n == name) return *NpyAsDoubles(*ParseNpy(npy));
  }
  ADD_FAILURE() << "no member " << name;
  return {};
}

// The kintree_table of `parents` as int64 (row 1 the joint ids).
std::string Tree(const std::vector<int64_t>& parents) {
  const int64_t n = static_cast<int64_t>(parents.size());
  std::vector<int64_t> t(2 * n);
  for (int64_t j = 0; j < n; ++j) {
    t[j] = parents[j];
    t[n + j] = j;
  }
  return SerializeNpy("<i8", {2, n}, t.data(), t.size() * 8);
}

std::vector<int64_t> SmplxParents() {
  return std::vector<int64_t>(kSmplxParents, kSmplxParents + 55);
}

TEST(BodyModelTest, ReadsTheSyntheticModel) {
  const Arrays arrays = SyntheticSmplxArrays(7);
  absl::StatusOr<SmplxBodyModel> model =
      ParseSmplxBodyModel(SyntheticNpz(arrays, false), "SMPLX_NEUTRAL.npz");
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(model->source, "SMPLX_NEUTRAL.npz");
  EXPECT_EQ(model->num_vertices, kV);
  EXPECT_EQ(model->num_shape_dirs, 20);
  EXPECT_EQ(model->num_pose_dirs, 486);
  EXPECT_EQ(model->v_template, Values(arrays, "v_template"));
  EXPECT_EQ(model->shapedirs, Values(arrays, "shapedirs"));
  EXPECT_EQ(model->posedirs, Values(arrays, "posedirs"));
  EXPECT_EQ(model->j_regressor, Values(arrays, "J_regressor"));
  EXPECT_EQ(model->weights, Values(arrays, "weights"));
  EXPECT_EQ(model->parents,
            std::vector<int>(kSmplxParents, kSmplxParents + 55));
  const std::vector<double> faces = Values(arrays, "f");
  ASSERT_EQ(model->faces.size(), faces.size());
  for (size_t i = 0; i < faces.size(); ++i) {
    EXPECT_EQ(model->faces[i], faces[i]);
  }
}

TEST(BodyModelTest, ReadsEveryLayoutVariant) {
  const absl::StatusOr<SmplxBodyModel> plain =
      ParseSmplxBodyModel(SyntheticSmplxModelNpz(3), "plain.npz");
  ASSERT_TRUE(plain.ok()) << plain.status();
  SyntheticModelOptions options;
  options.deflate = true;
  absl::StatusOr<SmplxBodyModel> deflated =
      ParseSmplxBodyModel(SyntheticSmplxModelNpz(3, options), "deflated.npz");
  ASSERT_TRUE(deflated.ok()) << deflated.status();
  EXPECT_EQ(deflated->shapedirs, plain->shapedirs);
  EXPECT_EQ(deflated->faces, plain->faces);

  options = {};
  options.posedirs_transposed = true;
  options.root_parent_minus_one = true;
  absl::StatusOr<SmplxBodyModel> transposed =
      ParseSmplxBodyModel(SyntheticSmplxModelNpz(3, options), "t.npz");
  ASSERT_TRUE(transposed.ok()) << transposed.status();
  EXPECT_EQ(transposed->posedirs, plain->posedirs);  // stored as (v, xyz, p)
  EXPECT_EQ(transposed->parents, plain->parents);

  options = {};
  options.float32 = true;
  absl::StatusOr<SmplxBodyModel> f32 =
      ParseSmplxBodyModel(SyntheticSmplxModelNpz(3, options), "f32.npz");
  ASSERT_TRUE(f32.ok()) << f32.status();
  for (size_t i = 0; i < plain->v_template.size(); ++i) {
    EXPECT_EQ(f32->v_template[i],
              static_cast<double>(static_cast<float>(plain->v_template[i])));
  }
  // int32 faces and an int32 tree with -1 are fine too.
  Arrays arrays = SyntheticSmplxArrays(3);
  std::vector<int32_t> faces(plain->faces.begin(), plain->faces.end());
  std::vector<int32_t> tree(110);
  for (int j = 0; j < 55; ++j) {
    tree[j] = kSmplxParents[j];
    tree[55 + j] = j;
  }
  arrays = With(arrays, "f",
                SerializeNpy("<i4", {static_cast<int64_t>(faces.size() / 3), 3},
                             faces.data(), faces.size() * 4));
  arrays = With(arrays, "kintree_table",
                SerializeNpy("<i4", {2, 55}, tree.data(), tree.size() * 4));
  absl::StatusOr<SmplxBodyModel> i32 =
      ParseSmplxBodyModel(SyntheticNpz(arrays, false), "i32.npz");
  ASSERT_TRUE(i32.ok()) << i32.status();
  EXPECT_EQ(i32->faces, plain->faces);
}

TEST(BodyModelTest, ReadSmplxBodyModelReadsTheFile) {
  const std::string path = ::testing::TempDir() + "/body_model_test.npz";
  std::ofstream(path, std::ios::binary) << SyntheticSmplxModelNpz(5);
  absl::StatusOr<SmplxBodyModel> model = ReadSmplxBodyModel(path);
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(model->source, path);
  EXPECT_EQ(ReadSmplxBodyModel(path + ".absent").status().code(),
            absl::StatusCode::kNotFound);
}

TEST(BodyModelTest, BadInputsRefusedNamingTheKey) {
  const Arrays good = SyntheticSmplxArrays(11);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> v_nan = Values(good, "v_template");
  v_nan[17] = nan;
  std::vector<double> w_inf = Values(good, "weights");
  w_inf[3] = std::numeric_limits<double>::infinity();
  std::vector<double> w_sum = Values(good, "weights");
  w_sum[0] += 0.5;
  std::vector<double> w_negative = Values(good, "weights");
  w_negative[0] = -w_negative[0];

  std::vector<int64_t> out_of_range = SmplxParents();
  out_of_range[30] = 54;
  std::vector<int64_t> negative = SmplxParents();
  negative[30] = -3;
  std::vector<int64_t> not_smplx = SmplxParents();
  not_smplx[5] = 1;  // right_knee under left_hip
  std::vector<int64_t> bad_root = SmplxParents();
  bad_root[0] = 0;
  std::vector<double> faces = Values(good, "f");
  std::vector<uint32_t> bad_faces(faces.begin(), faces.end());
  bad_faces[7] = kV;
  std::vector<int64_t> tree54 = SmplxParents();
  tree54.pop_back();
  std::vector<double> regressor54 = Values(good, "J_regressor");
  regressor54.resize(54 * kV);
  std::vector<double> weights54(kV * 54, 0.0);
  for (int i = 0; i < kV; ++i) weights54[i * 54] = 1;

  struct Case {
    const char* what;
    Arrays arrays;
    const char* key;
    const char* message;
  };
  const Case cases[] = {
      {"missing v_template", With(good, "v_template", ""), "'v_template'",
       "missing key"},
      {"missing weights", With(good, "weights", ""), "'weights'",
       "missing key"},
      {"missing f", With(good, "f", ""), "'f'", "missing key"},
      {"missing kintree_table", With(good, "kintree_table", ""),
       "'kintree_table'", "missing key"},
      {"shapedirs rank",
       With(good, "shapedirs", F8({10, 3}, std::vector<double>(30))),
       "'shapedirs'",
       "shape (10, 3) is not (V, 3, S), and v_template has 300 "
       "vertices"},
      {"shapedirs V",
       With(good, "shapedirs", F8({299, 3, 2}, std::vector<double>(299 * 6))),
       "'shapedirs'", "v_template has 300 vertices"},
      {"v_template not xyz",
       With(good, "v_template", F8({kV, 2}, std::vector<double>(kV * 2))),
       "'v_template'", "(V, 3)"},
      {"posedirs P",
       With(good, "posedirs",
            F8({kV, 3, 485}, std::vector<double>(kV * 3 * 485))),
       "'posedirs'", "(V, 3, 486)"},
      {"posedirs rank",
       With(good, "posedirs", F8({486}, std::vector<double>(486))),
       "'posedirs'", "(486, V * 3)"},
      {"v_template dtype",
       With(good, "v_template",
            SerializeNpy("<i4", {kV, 3}, std::vector<int32_t>(kV * 3).data(),
                         kV * 3 * 4)),
       "'v_template'", "dtype '<i4' is not float64 or float32"},
      {"weights float16",
       With(good, "weights",
            SerializeNpy("<f2", {kV, 55}, std::vector<uint16_t>(kV * 55).data(),
                         kV * 55 * 2)),
       "'weights'", "not float64 or float32"},
      {"f float", With(good, "f", F8({1, 3}, {0, 1, 2})), "'f'",
       "not int32, int64 or uint32"},
      {"tree text", With(good, "kintree_table", SerializeNpyUnicodeScalar("x")),
       "'kintree_table'", "(2, 55)"},
      {"NaN", With(good, "v_template", F8({kV, 3}, v_nan)), "'v_template'",
       "element 17 is nan"},
      {"infinity", With(good, "weights", F8({kV, 55}, w_inf)), "'weights'",
       "element 3 is inf"},
      {"weights sum", With(good, "weights", F8({kV, 55}, w_sum)), "'weights'",
       "vertex 0's weights sum to 1.5"},
      {"negative weight", With(good, "weights", F8({kV, 55}, w_negative)),
       "'weights'", "vertex 0 has weight -"},
      {"parent out of range", With(good, "kintree_table", Tree(out_of_range)),
       "'kintree_table'", "joint 30's parent 54 is out of range"},
      {"negative parent", With(good, "kintree_table", Tree(negative)),
       "'kintree_table'", "joint 30's parent -3 is out of range"},
      {"not SMPL-X's tree", With(good, "kintree_table", Tree(not_smplx)),
       "'kintree_table'", "joint 5's parent is 1, not SMPL-X's 2"},
      {"root with a parent", With(good, "kintree_table", Tree(bad_root)),
       "'kintree_table'", "the root's parent is 0"},
      {"face out of range",
       With(good, "f",
            SerializeNpy("<u4", {static_cast<int64_t>(bad_faces.size() / 3), 3},
                         bad_faces.data(), bad_faces.size() * 4)),
       "'f'", "face 2 has vertex 300, out of range"},
      {"54-joint tree", With(good, "kintree_table", Tree(tree54)),
       "'kintree_table'", "shape (2, 54) is not (2, 55)"},
      {"54-joint regressor",
       With(good, "J_regressor", F8({54, kV}, regressor54)), "'J_regressor'",
       "shape (54, 300) is not (55, V)"},
      {"54-joint weights", With(good, "weights", F8({kV, 54}, weights54)),
       "'weights'", "shape (300, 54) is not (V, 55)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    for (bool deflate : {false, true}) {
      absl::StatusOr<SmplxBodyModel> model =
          ParseSmplxBodyModel(SyntheticNpz(c.arrays, deflate), "bad.npz");
      ASSERT_FALSE(model.ok());
      EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument);
      EXPECT_THAT(model.status().message(), HasSubstr("bad.npz: "));
      EXPECT_THAT(model.status().message(), HasSubstr(c.key));
      EXPECT_THAT(model.status().message(), HasSubstr(c.message));
    }
  }
}

TEST(BodyModelTest, MalformedArchivesRefused) {
  const std::string npz = SyntheticSmplxModelNpz(2);
  for (size_t n : {size_t{0}, size_t{100}, npz.size() / 2, npz.size() - 1}) {
    EXPECT_EQ(ParseSmplxBodyModel(npz.substr(0, n), "cut.npz").status().code(),
              absl::StatusCode::kInvalidArgument)
        << n;
  }
  // A named member that is an object array is an error, not skipped.
  Arrays arrays = SyntheticSmplxArrays(2);
  for (auto& [name, npy] : arrays) {
    if (name == "f") {
      for (const auto& [other, object] : arrays) {
        if (other == "joint2num") npy = object;
      }
    }
  }
  absl::StatusOr<SmplxBodyModel> model =
      ParseSmplxBodyModel(SyntheticNpz(arrays, false), "obj.npz");
  EXPECT_THAT(model.status().message(), HasSubstr("'f.npy'"));
}

}  // namespace
}  // namespace mugl
