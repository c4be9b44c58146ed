#include "motion/body/body_model.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "motion/file_io.h"
#include "motion/kinematics.h"
#include "motion/npy.h"
#include "motion/npz_reader.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

// Far beyond SMPL-X's 10,475 vertices and 20,908 faces, small enough that
// every index and count fits an int.
constexpr int64_t kMaxVertices = int64_t{1} << 22;
constexpr int64_t kMaxFaces = int64_t{1} << 23;
constexpr int64_t kMaxShapeDirs = 4096;
constexpr int kPoseDirs = (kSmplxNumJoints - 1) * 9;  // 486
// SMPL-X v1.1 holds about 230 MB of these arrays in float64.
constexpr int64_t kMaxModelBytes = int64_t{2} << 30;
// How far a vertex's skinning weights may sum from 1.
constexpr double kWeightSumTolerance = 1e-3;

using Arrays = absl::flat_hash_map<std::string, NpyArray>;

std::string ShapeText(const std::vector<int64_t>& shape) {
  return absl::StrCat("(", absl::StrJoin(shape, ", "),
                      shape.size() == 1 ? ",)" : ")");
}

class ModelParser {
 public:
  ModelParser(absl::string_view source, Arrays arrays)
      : source_(source), arrays_(std::move(arrays)) {}

  absl::Status Bad(absl::string_view key, absl::string_view what) const {
    return absl::InvalidArgumentError(
        absl::StrCat(source_, ": key '", key, "': ", what));
  }

  absl::StatusOr<const NpyArray*> Get(absl::string_view key) const {
    auto it = arrays_.find(key);
    if (it == arrays_.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat(source_, ": missing key '", key, "'"));
    }
    return &it->second;
  }

  // The array's shape, which must have `rank` dimensions; `expected` (e.g.
  // "(V, 3)") and `why` go into the message.
  absl::StatusOr<std::vector<int64_t>> Shape(absl::string_view key,
                                             const NpyArray& array, size_t rank,
                                             absl::string_view expected,
                                             absl::string_view why = "") const {
    if (array.shape.size() != rank) {
      return Bad(key, absl::StrCat("shape ", ShapeText(array.shape), " is not ",
                                   expected, why));
    }
    return array.shape;
  }

  // Every element as double: float64 or float32 only, all finite.
  absl::StatusOr<std::vector<double>> Floats(absl::string_view key,
                                             const NpyArray& array) const {
    if (array.dtype != "<f8" && array.dtype != "<f4") {
      return Bad(key, absl::StrCat("dtype '", array.dtype,
                                   "' is not float64 or float32"));
    }
    absl::StatusOr<std::vector<double>> values = NpyAsDoubles(array);
    if (!values.ok()) return Bad(key, values.status().message());
    for (size_t i = 0; i < values->size(); ++i) {
      if (!std::isfinite((*values)[i])) {
        return Bad(key, absl::StrCat("element ", i, " is ", (*values)[i]));
      }
    }
    return values;
  }

  // Every element as int64: int32, int64 or uint32 only.
  absl::StatusOr<std::vector<int64_t>> Integers(absl::string_view key,
                                                const NpyArray& array) const {
    if (array.dtype != "<i4" && array.dtype != "<i8" && array.dtype != "<u4") {
      return Bad(key, absl::StrCat("dtype '", array.dtype,
                                   "' is not int32, int64 or uint32"));
    }
    const size_t n = array.data.size() / (array.dtype == "<i8" ? 8 : 4);
    std::vector<int64_t> out(n);
    for (size_t i = 0; i < n; ++i) {
      if (array.dtype == "<i8") {
        std::memcpy(&out[i], array.data.data() + i * 8, 8);
      } else if (array.dtype == "<i4") {
        int32_t v;
        std::memcpy(&v, array.data.data() + i * 4, 4);
        out[i] = v;
      } else {
        uint32_t v;
        std::memcpy(&v, array.data.data() + i * 4, 4);
        out[i] = v;
      }
    }
    return out;
  }

  absl::StatusOr<SmplxBodyModel> Parse() {
    SmplxBodyModel model;
    model.source = std::string(source_);

    MUGL_ASSIGN_OR_RETURN(const NpyArray* v_template, Get("v_template"));
    MUGL_ASSIGN_OR_RETURN(std::vector<int64_t> shape,
                          Shape("v_template", *v_template, 2, "(V, 3)"));
    if (shape[1] != 3 || shape[0] < 1 || shape[0] > kMaxVertices) {
      return Bad("v_template",
                 absl::StrCat("shape ", ShapeText(shape),
                              " is not (V, 3) with 1 <= V <= ", kMaxVertices));
    }
    const int64_t v = shape[0];
    model.num_vertices = static_cast<int>(v);
    MUGL_ASSIGN_OR_RETURN(model.v_template, Floats("v_template", *v_template));
    const std::string v_says =
        absl::StrCat(", and v_template has ", v, " vertices");

    MUGL_ASSIGN_OR_RETURN(const NpyArray* shapedirs, Get("shapedirs"));
    MUGL_ASSIGN_OR_RETURN(
        shape, Shape("shapedirs", *shapedirs, 3, "(V, 3, S)", v_says));
    if (shape[0] != v || shape[1] != 3) {
      return Bad("shapedirs", absl::StrCat("shape ", ShapeText(shape),
                                           " is not (V, 3, S)", v_says));
    }
    if (shape[2] < 1 || shape[2] > kMaxShapeDirs) {
      return Bad("shapedirs",
                 absl::StrCat("shape ", ShapeText(shape), " has ", shape[2],
                              " directions, not 1 to ", kMaxShapeDirs));
    }
    model.num_shape_dirs = static_cast<int>(shape[2]);
    MUGL_ASSIGN_OR_RETURN(model.shapedirs, Floats("shapedirs", *shapedirs));

    MUGL_ASSIGN_OR_RETURN(const NpyArray* posedirs, Get("posedirs"));
    if (posedirs->shape.size() == 3) {
      shape = posedirs->shape;
      if (shape[0] != v || shape[1] != 3 || shape[2] != kPoseDirs) {
        return Bad(
            "posedirs",
            absl::StrCat("shape ", ShapeText(shape), " is not (V, 3, ",
                         kPoseDirs, ") or (", kPoseDirs, ", V * 3)", v_says));
      }
      MUGL_ASSIGN_OR_RETURN(model.posedirs, Floats("posedirs", *posedirs));
    } else if (posedirs->shape.size() == 2) {
      shape = posedirs->shape;
      if (shape[0] != kPoseDirs || shape[1] != v * 3) {
        return Bad(
            "posedirs",
            absl::StrCat("shape ", ShapeText(shape), " is not (V, 3, ",
                         kPoseDirs, ") or (", kPoseDirs, ", V * 3)", v_says));
      }
      MUGL_ASSIGN_OR_RETURN(const std::vector<double> rows,
                            Floats("posedirs", *posedirs));
      // (P, V * 3) -> (V, 3, P).
      model.posedirs.resize(rows.size());
      const size_t n = static_cast<size_t>(v) * 3;
      for (size_t p = 0; p < static_cast<size_t>(kPoseDirs); ++p) {
        for (size_t i = 0; i < n; ++i) {
          model.posedirs[i * kPoseDirs + p] = rows[p * n + i];
        }
      }
    } else {
      return Bad(
          "posedirs",
          absl::StrCat("shape ", ShapeText(posedirs->shape), " is not (V, 3, ",
                       kPoseDirs, ") or (", kPoseDirs, ", V * 3)", v_says));
    }
    model.num_pose_dirs = kPoseDirs;

    MUGL_ASSIGN_OR_RETURN(const NpyArray* regressor, Get("J_regressor"));
    MUGL_ASSIGN_OR_RETURN(
        shape, Shape("J_regressor", *regressor, 2, "(55, V)", v_says));
    if (shape[0] != kSmplxNumJoints || shape[1] != v) {
      return Bad("J_regressor",
                 absl::StrCat("shape ", ShapeText(shape), " is not (",
                              kSmplxNumJoints, ", V)", v_says));
    }
    MUGL_ASSIGN_OR_RETURN(model.j_regressor, Floats("J_regressor", *regressor));

    MUGL_ASSIGN_OR_RETURN(const NpyArray* weights, Get("weights"));
    MUGL_ASSIGN_OR_RETURN(shape,
                          Shape("weights", *weights, 2, "(V, 55)", v_says));
    if (shape[0] != v || shape[1] != kSmplxNumJoints) {
      return Bad("weights",
                 absl::StrCat("shape ", ShapeText(shape), " is not (V, ",
                              kSmplxNumJoints, ")", v_says));
    }
    MUGL_ASSIGN_OR_RETURN(model.weights, Floats("weights", *weights));
    for (int64_t i = 0; i < v; ++i) {
      double sum = 0;
      for (int j = 0; j < kSmplxNumJoints; ++j) {
        const double w = model.weights[i * kSmplxNumJoints + j];
        if (w < 0) {
          return Bad("weights", absl::StrCat("vertex ", i, " has weight ", w,
                                             " on joint ", j));
        }
        sum += w;
      }
      if (std::abs(sum - 1) > kWeightSumTolerance) {
        return Bad("weights", absl::StrCat("vertex ", i, "'s weights sum to ",
                                           sum, ", not 1"));
      }
    }

    MUGL_RETURN_IF_ERROR(ParseTree(&model));
    MUGL_RETURN_IF_ERROR(ParseFaces(&model));
    return model;
  }

 private:
  absl::Status ParseTree(SmplxBodyModel* model) const {
    MUGL_ASSIGN_OR_RETURN(const NpyArray* tree, Get("kintree_table"));
    MUGL_ASSIGN_OR_RETURN(const std::vector<int64_t> shape,
                          Shape("kintree_table", *tree, 2, "(2, 55)"));
    if (shape[0] != 2 || shape[1] != kSmplxNumJoints) {
      return Bad("kintree_table",
                 absl::StrCat("shape ", ShapeText(shape), " is not (2, ",
                              kSmplxNumJoints, ")"));
    }
    MUGL_ASSIGN_OR_RETURN(const std::vector<int64_t> table,
                          Integers("kintree_table", *tree));
    model->parents.assign(kSmplxNumJoints, -1);
    for (int j = 0; j < kSmplxNumJoints; ++j) {
      const int64_t parent = table[j];
      const int64_t id = table[kSmplxNumJoints + j];
      if (id != j) {
        return Bad("kintree_table",
                   absl::StrCat("row 1 names joint ", id, " in column ", j,
                                "; expected the joints in order"));
      }
      if (j == 0) {
        if (parent != -1 && parent != 0xffffffffLL) {
          return Bad("kintree_table",
                     absl::StrCat("the root's parent is ", parent,
                                  ", not -1 or 2^32 - 1"));
        }
        continue;
      }
      if (parent < 0 || parent >= j) {
        return Bad("kintree_table",
                   absl::StrCat("joint ", j, "'s parent ", parent,
                                " is out of range (0 to ", j - 1, ")"));
      }
      model->parents[j] = static_cast<int>(parent);
    }
    for (int j = 0; j < kMuglNumJoints; ++j) {
      if (model->parents[j] != kMuglParents[j]) {
        return Bad("kintree_table",
                   absl::StrCat("joint ", j, "'s parent is ", model->parents[j],
                                ", not SMPL-X's ", kMuglParents[j],
                                " (not an SMPL-X tree)"));
      }
    }
    return absl::OkStatus();
  }

  absl::Status ParseFaces(SmplxBodyModel* model) const {
    MUGL_ASSIGN_OR_RETURN(const NpyArray* f, Get("f"));
    MUGL_ASSIGN_OR_RETURN(const std::vector<int64_t> shape,
                          Shape("f", *f, 2, "(F, 3)"));
    if (shape[1] != 3 || shape[0] < 1 || shape[0] > kMaxFaces) {
      return Bad("f",
                 absl::StrCat("shape ", ShapeText(shape),
                              " is not (F, 3) with 1 <= F <= ", kMaxFaces));
    }
    MUGL_ASSIGN_OR_RETURN(const std::vector<int64_t> faces, Integers("f", *f));
    model->faces.resize(faces.size());
    for (size_t i = 0; i < faces.size(); ++i) {
      if (faces[i] < 0 || faces[i] >= model->num_vertices) {
        return Bad("f", absl::StrCat(
                            "face ", i / 3, " has vertex ", faces[i],
                            ", out of range (V = ", model->num_vertices, ")"));
      }
      model->faces[i] = static_cast<int32_t>(faces[i]);
    }
    return absl::OkStatus();
  }

  absl::string_view source_;
  Arrays arrays_;
};

}  // namespace

absl::StatusOr<SmplxBodyModel> ParseSmplxBodyModel(absl::string_view bytes,
                                                   absl::string_view source) {
  NpzReadOptions options;
  options.only = {"v_template", "shapedirs",     "posedirs", "J_regressor",
                  "weights",    "kintree_table", "f"};
  options.max_total_bytes = kMaxModelBytes;
  MUGL_ASSIGN_OR_RETURN(Arrays arrays, ParseNpz(bytes, source, options));
  return ModelParser(source, std::move(arrays)).Parse();
}

absl::StatusOr<SmplxBodyModel> ReadSmplxBodyModel(const std::string& path) {
  MUGL_ASSIGN_OR_RETURN(const std::string bytes,
                        ReadWholeFile(path, kNoFileSizeLimit));
  return ParseSmplxBodyModel(bytes, path);
}

}  // namespace mugl
