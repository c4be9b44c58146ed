#include "train/smplx_motion_file.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "motion/file_io.h"
#include "motion/npy.h"
#include "motion/npz_reader.h"
#include "motion/status_macros.h"
#include "nlohmann/json.hpp"

namespace mugl {
namespace {

using Arrays = absl::flat_hash_map<std::string, NpyArray>;

constexpr uint64_t kMaxFileBytes = uint64_t{4} << 30;
constexpr int kMaxJsonDepth = 16;
constexpr size_t kMaxMetadataBytes = size_t{1} << 20;
constexpr int kSchemaJoints = kSmplxFileJoints;

std::string ShapeText(const std::vector<int64_t>& shape) {
  if (shape.size() == 1) return absl::StrCat("(", shape[0], ",)");
  return absl::StrCat("(", absl::StrJoin(shape, ", "), ")");
}

class FileChecker {
 public:
  FileChecker(absl::string_view source, const Arrays& arrays)
      : source_(source), arrays_(arrays) {}

  absl::Status Fail(absl::string_view key, absl::string_view what) const {
    return absl::InvalidArgumentError(
        absl::StrCat(source_, ": key '", key, "': ", what));
  }

  const NpyArray* Find(absl::string_view key) const {
    auto it = arrays_.find(key);
    return it == arrays_.end() ? nullptr : &it->second;
  }

  // The array's elements as doubles, if it is numeric and finite; `row`
  // elements make one frame in messages (0: no frames).
  absl::StatusOr<std::vector<double>> Numbers(absl::string_view key,
                                              const NpyArray& array,
                                              int64_t row) const {
    const std::string& d = array.dtype;
    if (d.size() < 3 || (d[1] != 'f' && d[1] != 'i' && d[1] != 'u')) {
      return Fail(key, absl::StrCat("dtype ", d, " is not numeric"));
    }
    absl::StatusOr<std::vector<double>> values = NpyAsDoubles(array);
    if (!values.ok()) return Fail(key, values.status().message());
    for (size_t i = 0; i < values->size(); ++i) {
      if (!std::isfinite((*values)[i])) {
        if (row > 0) {
          return Fail(key, absl::StrCat("frame ", i / row,
                                        ": NaN or infinity "
                                        "at element ",
                                        i % row));
        }
        return Fail(key, absl::StrCat("NaN or infinity at element ", i));
      }
    }
    return values;
  }

 private:
  std::string source_;
  const Arrays& arrays_;
};

// A numpy string scalar as UTF-8: "<U<n>" (numpy's str, NpyUnicodeScalarAsUtf8)
// or "|S<n>" bytes, trailing NULs dropped.
absl::StatusOr<std::string> StringScalar(const NpyArray& array) {
  const std::string& d = array.dtype;
  if (d.size() >= 2 && d[1] == 'U') return NpyUnicodeScalarAsUtf8(array);
  if (d.size() >= 2 && d[1] == 'S') {
    if (!array.shape.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("shape ", ShapeText(array.shape), " is not a scalar"));
    }
    std::string out(array.data.begin(), array.data.end());
    while (!out.empty() && out.back() == '\0') out.pop_back();
    return out;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("dtype ", d, " is not a string"));
}

bool TooDeep(absl::string_view text) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return true;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return false;
}

// mugl_metadata: checks what it says against the file and keeps what the
// converter uses.
absl::Status ReadMetadata(const FileChecker& check, const NpyArray& array,
                          SmplxMotionFile* file) {
  constexpr absl::string_view kKey = "mugl_metadata";
  absl::StatusOr<std::string> text = StringScalar(array);
  if (!text.ok()) return check.Fail(kKey, text.status().message());
  if (text->size() > kMaxMetadataBytes) {
    return check.Fail(kKey, "longer than 1 MiB");
  }
  if (TooDeep(*text)) {
    return check.Fail(kKey, absl::StrCat("JSON nested deeper than ",
                                         kMaxJsonDepth, " levels"));
  }
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(text->begin(), text->end());
  } catch (const std::exception& e) {
    return check.Fail(kKey, absl::StrCat("not JSON: ", e.what()));
  }
  if (!meta.is_object()) return check.Fail(kKey, "not a JSON object");
  auto field = [&](const char* name) -> const nlohmann::json* {
    auto it = meta.find(name);
    return it == meta.end() || it->is_null() ? nullptr : &*it;
  };
  if (const nlohmann::json* schema = field("schema")) {
    if (!schema->is_string() || *schema != "mugl.smplx.v1") {
      return check.Fail(kKey, absl::StrCat("schema ", schema->dump(),
                                           " is not \"mugl.smplx.v1\""));
    }
  }
  if (const nlohmann::json* up = field("up")) {
    if (*up == "z") {
      file->up = SmplxFileUp::kZ;
    } else if (*up == "y") {
      file->up = SmplxFileUp::kY;
    } else {
      return check.Fail(
          kKey, absl::StrCat("up ", up->dump(), " is neither \"z\" nor \"y\""));
    }
  }
  if (const nlohmann::json* fps = field("fps")) {
    if (!fps->is_number() ||
        std::abs(fps->get<double>() - file->fps) > 1e-6 * file->fps) {
      return check.Fail(
          kKey, absl::StrCat("fps ", fps->dump(),
                             " is not the file's frame rate ", file->fps));
    }
  }
  if (const nlohmann::json* frames = field("num_frames")) {
    if (!frames->is_number_integer() ||
        frames->get<int64_t>() != file->num_frames) {
      return check.Fail(
          kKey,
          absl::StrCat("num_frames ", frames->dump(), " is not the file's ",
                       file->num_frames, " frames of poses"));
    }
  }
  if (const nlohmann::json* person = field("person")) {
    if (!person->is_number_integer() ||
        (person->get<int64_t>() != 1 && person->get<int64_t>() != 2)) {
      return check.Fail(
          kKey, absl::StrCat("person ", person->dump(), " is not 1 or 2"));
    }
    file->person = person->get<int>();
  }
  if (const nlohmann::json* centre = field("camera_centre")) {
    bool ok = centre->is_array() && centre->size() == 3;
    std::array<double, 3> c{};
    for (int a = 0; ok && a < 3; ++a) {
      ok =
          (*centre)[a].is_number() && std::isfinite((*centre)[a].get<double>());
      if (ok) c[a] = (*centre)[a].get<double>();
    }
    if (!ok) {
      return check.Fail(kKey, "camera_centre is not three finite numbers");
    }
    file->camera_centre = c;
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<SmplxMotionFile> ParseSmplxMotionFile(absl::string_view bytes,
                                                     absl::string_view source) {
  NpzReadOptions options;
  options.only = {"poses",
                  "trans",
                  "betas",
                  "mocap_frame_rate",
                  "mocap_framerate",
                  "mocframerate",
                  "mocap_time_length",
                  "mugl_rest_joints",
                  "mugl_metadata",
                  "surface_model_type"};
  options.max_total_bytes = int64_t{2} << 30;
  MUGL_ASSIGN_OR_RETURN(Arrays arrays, ParseNpz(bytes, source, options));
  FileChecker check(source, arrays);
  SmplxMotionFile file;
  file.source = std::string(source);

  // Frame rate.
  const char* rate_key = nullptr;
  const NpyArray* rate = nullptr;
  for (const char* key :
       {"mocap_frame_rate", "mocap_framerate", "mocframerate"}) {
    if ((rate = check.Find(key)) != nullptr) {
      rate_key = key;
      break;
    }
  }
  if (rate == nullptr) {
    return check.Fail("mocap_frame_rate",
                      "missing (nor is there 'mocap_framerate' or "
                      "'mocframerate')");
  }
  {
    MUGL_ASSIGN_OR_RETURN(std::vector<double> v,
                          check.Numbers(rate_key, *rate, 0));
    if (v.size() != 1) {
      return check.Fail(rate_key, absl::StrCat("shape ", ShapeText(rate->shape),
                                               " is not a scalar"));
    }
    if (!(v[0] > 0 && v[0] <= kSmplxFileMaxFps)) {
      return check.Fail(rate_key,
                        absl::StrCat("frame rate ", v[0], " is not in (0, ",
                                     kSmplxFileMaxFps, "]"));
    }
    file.fps = v[0];
  }

  // Poses.
  const NpyArray* poses = check.Find("poses");
  if (poses == nullptr) return check.Fail("poses", "missing");
  if (poses->shape.size() != 2) {
    return check.Fail("poses", absl::StrCat("shape ", ShapeText(poses->shape),
                                            ", expected (T, 165) or (T, P) "
                                            "with P >= 66"));
  }
  const int64_t frames = poses->shape[0];
  const int64_t width = poses->shape[1];
  if (width < 66 || width % 3 != 0) {
    return check.Fail(
        "poses", absl::StrCat("shape ", ShapeText(poses->shape), ": ", width,
                              " numbers a frame do not fit root + 21 body "
                              "joints (66) and whole joints of 3"));
  }
  if (frames < 1 || frames > kSmplxFileMaxFrames) {
    return check.Fail("poses", absl::StrCat(frames, " frames, expected 1 to ",
                                            kSmplxFileMaxFrames));
  }
  file.num_frames = static_cast<int>(frames);
  bool has_face = width >= 72 && width != 156;
  if (const NpyArray* type = check.Find("surface_model_type")) {
    absl::StatusOr<std::string> text = StringScalar(*type);
    if (!text.ok()) {
      return check.Fail("surface_model_type", text.status().message());
    }
    const std::string lower = absl::AsciiStrToLower(*text);
    if (lower == "smpl" || lower == "smplh" || lower == "smpl+h") {
      has_face = false;
    }
  }
  {
    MUGL_ASSIGN_OR_RETURN(std::vector<double> v,
                          check.Numbers("poses", *poses, width));
    file.pose.assign(static_cast<size_t>(frames) * kSmplxFileJoints * 3, 0.0);
    const int used = has_face ? kSmplxFileJoints * 3 : 66;
    for (int64_t t = 0; t < frames; ++t) {
      std::memcpy(file.pose.data() + t * kSmplxFileJoints * 3,
                  v.data() + t * width, used * sizeof(double));
    }
  }

  // Translation.
  const NpyArray* trans = check.Find("trans");
  if (trans == nullptr) return check.Fail("trans", "missing");
  if (trans->shape.size() != 2 || trans->shape[1] != 3 ||
      trans->shape[0] != frames) {
    return check.Fail(
        "trans", absl::StrCat("shape ", ShapeText(trans->shape), ", expected (",
                              frames, ", 3) as poses"));
  }
  MUGL_ASSIGN_OR_RETURN(file.trans, check.Numbers("trans", *trans, 3));

  // Shape.
  if (const NpyArray* betas = check.Find("betas")) {
    const bool vector = betas->shape.size() == 1 ||
                        (betas->shape.size() == 2 && betas->shape[0] == 1);
    if (!vector) {
      return check.Fail("betas", absl::StrCat("shape ", ShapeText(betas->shape),
                                              ", expected (n,) or (1, n)"));
    }
    MUGL_ASSIGN_OR_RETURN(file.betas, check.Numbers("betas", *betas, 0));
  }
  if (const NpyArray* rest = check.Find("mugl_rest_joints")) {
    if (rest->shape != std::vector<int64_t>{kSchemaJoints, 3}) {
      return check.Fail(
          "mugl_rest_joints",
          absl::StrCat("shape ", ShapeText(rest->shape), ", expected (24, 3)"));
    }
    MUGL_ASSIGN_OR_RETURN(file.rest_joints,
                          check.Numbers("mugl_rest_joints", *rest, 3));
  }
  if (const NpyArray* length = check.Find("mocap_time_length")) {
    MUGL_ASSIGN_OR_RETURN(std::vector<double> v,
                          check.Numbers("mocap_time_length", *length, 0));
    if (v.size() != 1) {
      return check.Fail("mocap_time_length", "not a scalar");
    }
    const double stated = v[0] * file.fps;  // in frames
    if (std::abs(stated - static_cast<double>(frames)) > 1.0 + 1e-6) {
      return check.Fail(
          "mocap_time_length",
          absl::StrCat(v[0], " s is ", stated, " frames at ", file.fps,
                       " fps, but poses has ", frames, " frames"));
    }
  }
  if (const NpyArray* meta = check.Find("mugl_metadata")) {
    MUGL_RETURN_IF_ERROR(ReadMetadata(check, *meta, &file));
  }
  return file;
}

absl::StatusOr<SmplxMotionFile> ReadSmplxMotionFile(const std::string& path) {
  MUGL_ASSIGN_OR_RETURN(std::string bytes, ReadWholeFile(path, kMaxFileBytes));
  return ParseSmplxMotionFile(bytes, path);
}

}  // namespace mugl
