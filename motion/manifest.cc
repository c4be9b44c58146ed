#include "motion/manifest.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <utility>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

using Json = nlohmann::json;

// Sizes above this are refused, so that products such as num_joints * 3
// cannot overflow and nobody mistakes a corrupt value for a network.
constexpr int kMaxSize = 1 << 20;
constexpr size_t kMaxModelVersionChars = 128;
constexpr size_t kMaxTextChars = 4096;
constexpr int kMaxDetailsDepth = 32;
constexpr int kMaxJsonDepth = 64;

absl::Status FieldError(absl::string_view field, absl::string_view message) {
  return absl::InvalidArgumentError(
      absl::StrCat("manifest.", field, ": ", message));
}

std::string Indexed(absl::string_view field, size_t i) {
  return absl::StrCat(field, "[", i, "]");
}

bool HasControlChars(absl::string_view s) {
  for (char c : s) {
    const auto b = static_cast<unsigned char>(c);
    if (b < 0x20 || b == 0x7f) return true;
  }
  return false;
}

bool IsPrintableAscii(absl::string_view s) {
  for (char c : s) {
    if (c < 0x20 || c > 0x7e) return false;
  }
  return true;
}

// UTF-8 text without control characters, at most kMaxTextChars bytes.
absl::Status CheckText(absl::string_view field, absl::string_view s,
                       bool allow_empty) {
  if (s.empty() && !allow_empty) return FieldError(field, "must not be empty");
  if (s.size() > kMaxTextChars) {
    return FieldError(field, absl::StrCat("longer than ", kMaxTextChars,
                                          " bytes (", s.size(), ")"));
  }
  if (!IsValidUtf8(s)) return FieldError(field, "is not valid UTF-8");
  if (HasControlChars(s)) {
    return FieldError(field, "contains control characters");
  }
  return absl::OkStatus();
}

absl::Status CheckFiniteFloats(absl::string_view field,
                               const std::vector<float>& values) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return FieldError(Indexed(field, i), "is not finite");
    }
  }
  return absl::OkStatus();
}

// Details must survive a JSON round trip: bounded depth, UTF-8 strings and
// keys, finite numbers. Recursion is bounded by kMaxDetailsDepth.
absl::Status CheckDetails(const Json& j, int depth) {
  constexpr absl::string_view kField = "provenance.details";
  if (depth > kMaxDetailsDepth) {
    return FieldError(kField, absl::StrCat("nested deeper than ",
                                           kMaxDetailsDepth, " levels"));
  }
  if (j.is_string()) {
    if (!IsValidUtf8(j.get_ref<const std::string&>())) {
      return FieldError(kField, "contains a string that is not valid UTF-8");
    }
  } else if (j.is_number_float()) {
    if (!std::isfinite(j.get<double>())) {
      return FieldError(kField, "contains a number that is not finite");
    }
  } else if (j.is_binary()) {
    return FieldError(kField, "contains a binary value");
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!IsValidUtf8(it.key())) {
        return FieldError(kField, "contains a key that is not valid UTF-8");
      }
      MUGL_RETURN_IF_ERROR(CheckDetails(it.value(), depth + 1));
    }
  } else if (j.is_array()) {
    for (const Json& element : j) {
      MUGL_RETURN_IF_ERROR(CheckDetails(element, depth + 1));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckSizeMatches(absl::string_view field, size_t actual,
                              size_t expected,
                              absl::string_view expected_what) {
  if (actual == expected) return absl::OkStatus();
  return FieldError(field, absl::StrCat("has ", actual, " entries, expected ",
                                        expected, " (", expected_what, ")"));
}

}  // namespace

absl::Status ValidateManifest(const Manifest& m) {
  if (m.format_version != kManifestFormatVersion) {
    return FieldError(
        "format_version",
        absl::StrCat(m.format_version, " is not supported (this build reads ",
                     kManifestFormatVersion, ")"));
  }
  if (m.model_version.empty()) {
    return FieldError("model_version", "must not be empty");
  }
  if (m.model_version.size() > kMaxModelVersionChars) {
    return FieldError(
        "model_version",
        absl::StrCat("longer than ", kMaxModelVersionChars, " characters (",
                     m.model_version.size(), ")"));
  }
  if (!IsPrintableAscii(m.model_version)) {
    return FieldError("model_version", "must be printable ASCII");
  }

  const ArchitectureSizes& s = m.sizes;
  const std::pair<const char*, int> sizes[] = {
      {"num_classes", s.num_classes}, {"num_people", s.num_people},
      {"num_joints", s.num_joints},   {"num_frames", s.num_frames},
      {"latent_dim", s.latent_dim},   {"num_components", s.num_components}};
  for (const auto& [name, value] : sizes) {
    if (value < 1 || value > kMaxSize) {
      return FieldError(absl::StrCat("sizes.", name),
                        absl::StrCat(value, " is not in 1..", kMaxSize));
    }
  }
  const size_t num_classes = s.num_classes;

  MUGL_RETURN_IF_ERROR(CheckSizeMatches("class_names", m.class_names.size(),
                                        num_classes, "sizes.num_classes"));
  for (size_t i = 0; i < m.class_names.size(); ++i) {
    MUGL_RETURN_IF_ERROR(CheckText(Indexed("class_names", i), m.class_names[i],
                                   /*allow_empty=*/false));
  }
  MUGL_RETURN_IF_ERROR(CheckSizeMatches("class_num_people",
                                        m.class_num_people.size(), num_classes,
                                        "sizes.num_classes"));
  for (size_t i = 0; i < m.class_num_people.size(); ++i) {
    const int p = m.class_num_people[i];
    if (p < 1 || p > s.num_people) {
      return FieldError(Indexed("class_num_people", i),
                        absl::StrCat(p, " is not in 1..sizes.num_people (",
                                     s.num_people, ")"));
    }
  }
  if (!m.class_ntu_action.empty()) {
    MUGL_RETURN_IF_ERROR(
        CheckSizeMatches("class_ntu_action", m.class_ntu_action.size(),
                         num_classes, "sizes.num_classes, or empty"));
    for (size_t i = 0; i < m.class_ntu_action.size(); ++i) {
      if (m.class_ntu_action[i] < 1) {
        return FieldError(Indexed("class_ntu_action", i),
                          absl::StrCat(m.class_ntu_action[i], " is not >= 1"));
      }
    }
  }

  const size_t num_joints = s.num_joints;
  MUGL_RETURN_IF_ERROR(CheckSizeMatches(
      "rest_pose", m.rest_pose.size(), num_joints * 3, "sizes.num_joints * 3"));
  MUGL_RETURN_IF_ERROR(CheckFiniteFloats("rest_pose", m.rest_pose));
  MUGL_RETURN_IF_ERROR(CheckSizeMatches("parents", m.parents.size(), num_joints,
                                        "sizes.num_joints"));
  if (m.parents[0] != -1) {
    return FieldError("parents[0]",
                      absl::StrCat(m.parents[0], " is not -1 (the root)"));
  }
  for (size_t j = 1; j < m.parents.size(); ++j) {
    const int p = m.parents[j];
    if (p < 0 || static_cast<size_t>(p) >= j) {
      return FieldError(
          Indexed("parents", j),
          absl::StrCat(p,
                       " is out of order: a joint's parent must come before "
                       "it (0 <= parents[j] < j)"));
    }
  }

  if (m.viewpoints.empty() || m.viewpoints.size() % 6 != 0) {
    return FieldError("viewpoints",
                      absl::StrCat("has ", m.viewpoints.size(),
                                   " values, expected a positive multiple of 6 "
                                   "(6 per viewpoint)"));
  }
  MUGL_RETURN_IF_ERROR(CheckFiniteFloats("viewpoints", m.viewpoints));

  if (!(m.length_threshold > 0.0f && m.length_threshold < 1.0f)) {
    return FieldError("length_threshold",
                      absl::StrCat(m.length_threshold, " is not in (0, 1)"));
  }
  if (!(m.fps > 0.0f && std::isfinite(m.fps))) {
    return FieldError("fps", absl::StrCat(m.fps, " is not a positive number"));
  }

  const Provenance& p = m.provenance;
  if (p.kind != "imported" && p.kind != "trained" && p.kind != "random") {
    return FieldError("provenance.kind",
                      absl::StrCat("\"", absl::CHexEscape(p.kind),
                                   "\" is not one of imported, trained, "
                                   "random"));
  }
  MUGL_RETURN_IF_ERROR(CheckText("provenance.source_file", p.source_file,
                                 /*allow_empty=*/true));
  if (!p.source_sha256.empty()) {
    bool ok = p.source_sha256.size() == 64;
    for (char c : p.source_sha256) {
      ok = ok && ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'));
    }
    if (!ok) {
      return FieldError("provenance.source_sha256",
                        "must be empty or 64 lowercase hex digits");
    }
  }
  if (!p.details.is_null() && !p.details.is_object()) {
    return FieldError("provenance.details", "must be a JSON object");
  }
  MUGL_RETURN_IF_ERROR(CheckDetails(p.details, 0));
  if (p.created_utc.size() > 64 || !IsPrintableAscii(p.created_utc)) {
    return FieldError("provenance.created_utc",
                      "must be printable ASCII of at most 64 characters");
  }
  return absl::OkStatus();
}

nlohmann::json ManifestToJson(const Manifest& m) {
  auto floats = [](const std::vector<float>& values) {
    Json array = Json::array();
    for (float v : values) array.push_back(static_cast<double>(v));
    return array;
  };
  Json j = Json::object();
  j["format_version"] = m.format_version;
  j["model_version"] = m.model_version;
  j["sizes"] = {{"num_classes", m.sizes.num_classes},
                {"num_people", m.sizes.num_people},
                {"num_joints", m.sizes.num_joints},
                {"num_frames", m.sizes.num_frames},
                {"latent_dim", m.sizes.latent_dim},
                {"num_components", m.sizes.num_components}};
  j["class_names"] = m.class_names;
  j["class_num_people"] = m.class_num_people;
  j["class_ntu_action"] = m.class_ntu_action;
  j["rest_pose"] = floats(m.rest_pose);
  j["parents"] = m.parents;
  j["viewpoints"] = floats(m.viewpoints);
  j["length_threshold"] = static_cast<double>(m.length_threshold);
  j["fps"] = static_cast<double>(m.fps);
  Json provenance = Json::object();
  provenance["kind"] = m.provenance.kind;
  provenance["source_file"] = m.provenance.source_file;
  provenance["source_sha256"] = m.provenance.source_sha256;
  provenance["details"] =
      m.provenance.details.is_null() ? Json::object() : m.provenance.details;
  provenance["created_utc"] = m.provenance.created_utc;
  j["provenance"] = std::move(provenance);
  return j;
}

namespace {

// Typed readers: each refuses a value of the wrong JSON type, naming `field`.
absl::Status ReadInt(const Json& v, const std::string& field, int* out) {
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u > static_cast<uint64_t>(std::numeric_limits<int>::max())) {
      return FieldError(field, "integer out of range");
    }
    *out = static_cast<int>(u);
    return absl::OkStatus();
  }
  if (v.is_number_integer()) {
    const int64_t i = v.get<int64_t>();
    if (i < std::numeric_limits<int>::min() ||
        i > std::numeric_limits<int>::max()) {
      return FieldError(field, "integer out of range");
    }
    *out = static_cast<int>(i);
    return absl::OkStatus();
  }
  return FieldError(field,
                    absl::StrCat("must be an integer, not ", v.type_name()));
}

absl::Status ReadFloat(const Json& v, const std::string& field, float* out) {
  if (!v.is_number()) {
    return FieldError(field,
                      absl::StrCat("must be a number, not ", v.type_name()));
  }
  const double d = v.get<double>();
  if (!std::isfinite(d) || std::fabs(d) > FLT_MAX) {
    return FieldError(field, "number out of float range");
  }
  *out = static_cast<float>(d);
  return absl::OkStatus();
}

absl::Status ReadString(const Json& v, const std::string& field,
                        std::string* out) {
  if (!v.is_string()) {
    return FieldError(field,
                      absl::StrCat("must be a string, not ", v.type_name()));
  }
  *out = v.get<std::string>();
  return absl::OkStatus();
}

template <typename T, typename ReadFn>
absl::Status ReadArray(const Json& v, const std::string& field,
                       std::vector<T>* out, ReadFn read) {
  if (!v.is_array()) {
    return FieldError(field,
                      absl::StrCat("must be an array, not ", v.type_name()));
  }
  out->clear();
  out->reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    T value{};
    MUGL_RETURN_IF_ERROR(read(v[i], Indexed(field, i), &value));
    out->push_back(std::move(value));
  }
  return absl::OkStatus();
}

// Depth of `j`, counting at most up to `limit + 1` (so recursion is bounded).
int CappedDepth(const Json& j, int limit) {
  if (limit < 0 || !j.is_structured()) return 0;
  int deepest = 0;
  for (const Json& child : j) {
    deepest = std::max(deepest, CappedDepth(child, limit - 1));
    if (deepest > limit) break;
  }
  return deepest + 1;
}

absl::StatusOr<Manifest> ManifestFromJsonImpl(const Json& j) {
  if (!j.is_object()) {
    return absl::InvalidArgumentError("manifest: must be a JSON object");
  }
  Manifest m;
  // The version decides what the rest means, so it is checked first.
  if (j.contains("format_version")) {
    MUGL_RETURN_IF_ERROR(
        ReadInt(j.at("format_version"), "format_version", &m.format_version));
    if (m.format_version != kManifestFormatVersion) {
      return FieldError(
          "format_version",
          absl::StrCat(m.format_version, " is not supported (this build reads ",
                       kManifestFormatVersion, ")"));
    }
  }

  static constexpr const char* kRequired[] = {
      "format_version",   "model_version", "sizes",     "class_names",
      "class_num_people", "rest_pose",     "parents",   "viewpoints",
      "length_threshold", "fps",           "provenance"};
  static constexpr const char* kSizes[] = {"num_classes", "num_people",
                                           "num_joints",  "num_frames",
                                           "latent_dim",  "num_components"};
  std::vector<std::string> missing;
  for (const char* key : kRequired) {
    if (!j.contains(key)) missing.push_back(key);
  }
  if (j.contains("sizes") && j.at("sizes").is_object()) {
    for (const char* key : kSizes) {
      if (!j.at("sizes").contains(key)) {
        missing.push_back(absl::StrCat("sizes.", key));
      }
    }
  }
  if (j.contains("provenance") && j.at("provenance").is_object() &&
      !j.at("provenance").contains("kind")) {
    missing.push_back("provenance.kind");
  }
  if (!missing.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "manifest: missing required keys: ", absl::StrJoin(missing, ", ")));
  }

  MUGL_RETURN_IF_ERROR(
      ReadString(j.at("model_version"), "model_version", &m.model_version));

  const Json& sizes = j.at("sizes");
  if (!sizes.is_object()) {
    return FieldError(
        "sizes", absl::StrCat("must be an object, not ", sizes.type_name()));
  }
  int* const size_fields[] = {&m.sizes.num_classes, &m.sizes.num_people,
                              &m.sizes.num_joints,  &m.sizes.num_frames,
                              &m.sizes.latent_dim,  &m.sizes.num_components};
  for (size_t i = 0; i < std::size(kSizes); ++i) {
    MUGL_RETURN_IF_ERROR(ReadInt(sizes.at(kSizes[i]),
                                 absl::StrCat("sizes.", kSizes[i]),
                                 size_fields[i]));
  }

  MUGL_RETURN_IF_ERROR(ReadArray(j.at("class_names"), "class_names",
                                 &m.class_names, ReadString));
  MUGL_RETURN_IF_ERROR(ReadArray(j.at("class_num_people"), "class_num_people",
                                 &m.class_num_people, ReadInt));
  if (j.contains("class_ntu_action") && !j.at("class_ntu_action").is_null()) {
    MUGL_RETURN_IF_ERROR(ReadArray(j.at("class_ntu_action"), "class_ntu_action",
                                   &m.class_ntu_action, ReadInt));
  }
  MUGL_RETURN_IF_ERROR(
      ReadArray(j.at("rest_pose"), "rest_pose", &m.rest_pose, ReadFloat));
  MUGL_RETURN_IF_ERROR(
      ReadArray(j.at("parents"), "parents", &m.parents, ReadInt));
  MUGL_RETURN_IF_ERROR(
      ReadArray(j.at("viewpoints"), "viewpoints", &m.viewpoints, ReadFloat));
  MUGL_RETURN_IF_ERROR(ReadFloat(j.at("length_threshold"), "length_threshold",
                                 &m.length_threshold));
  MUGL_RETURN_IF_ERROR(ReadFloat(j.at("fps"), "fps", &m.fps));

  const Json& p = j.at("provenance");
  if (!p.is_object()) {
    return FieldError("provenance",
                      absl::StrCat("must be an object, not ", p.type_name()));
  }
  MUGL_RETURN_IF_ERROR(
      ReadString(p.at("kind"), "provenance.kind", &m.provenance.kind));
  if (p.contains("source_file")) {
    MUGL_RETURN_IF_ERROR(ReadString(p.at("source_file"),
                                    "provenance.source_file",
                                    &m.provenance.source_file));
  }
  if (p.contains("source_sha256")) {
    MUGL_RETURN_IF_ERROR(ReadString(p.at("source_sha256"),
                                    "provenance.source_sha256",
                                    &m.provenance.source_sha256));
  }
  if (p.contains("created_utc")) {
    MUGL_RETURN_IF_ERROR(ReadString(p.at("created_utc"),
                                    "provenance.created_utc",
                                    &m.provenance.created_utc));
  }
  if (p.contains("details") && !p.at("details").is_null()) {
    const Json& details = p.at("details");
    if (!details.is_object()) {
      return FieldError(
          "provenance.details",
          absl::StrCat("must be an object, not ", details.type_name()));
    }
    // Checked before copying: copying a JSON value recurses.
    if (CappedDepth(details, kMaxDetailsDepth) > kMaxDetailsDepth) {
      return FieldError(
          "provenance.details",
          absl::StrCat("nested deeper than ", kMaxDetailsDepth, " levels"));
    }
    m.provenance.details = details;
  } else {
    m.provenance.details = Json::object();
  }

  MUGL_RETURN_IF_ERROR(ValidateManifest(m));
  return m;
}

}  // namespace

absl::StatusOr<Manifest> ManifestFromJson(const nlohmann::json& json) {
  try {
    return ManifestFromJsonImpl(json);
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest: unreadable JSON value: ", e.what()));
  }
}

absl::StatusOr<Manifest> ParseManifestJson(absl::string_view text) {
  // Bound the nesting before building a tree: copying, dumping and comparing
  // JSON values recurse. For valid JSON this scan finds the exact depth; for
  // invalid JSON the parser below fails anyway.
  int depth = 0;
  bool in_string = false;
  bool escaped = false;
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
      if (++depth > kMaxJsonDepth) {
        return absl::InvalidArgumentError(absl::StrCat(
            "manifest: JSON nested deeper than ", kMaxJsonDepth, " levels"));
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  Json j;
  try {
    j = Json::parse(text.begin(), text.end());
  } catch (const Json::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest: malformed JSON: ", e.what()));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest: cannot parse JSON: ", e.what()));
  }
  return ManifestFromJson(j);
}

bool IsValidUtf8(absl::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    int extra = 0;
    uint32_t cp = 0;
    uint32_t min_cp = 0;
    if ((c & 0xe0) == 0xc0) {
      extra = 1, cp = c & 0x1f, min_cp = 0x80;
    } else if ((c & 0xf0) == 0xe0) {
      extra = 2, cp = c & 0x0f, min_cp = 0x800;
    } else if ((c & 0xf8) == 0xf0) {
      extra = 3, cp = c & 0x07, min_cp = 0x10000;
    } else {
      return false;
    }
    if (s.size() - i <= static_cast<size_t>(extra)) return false;
    for (int k = 1; k <= extra; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3f);
    }
    if (cp < min_cp || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) {
      return false;
    }
    i += extra + 1;
  }
  return true;
}

}  // namespace mugl
