// The manifest of a native checkpoint: what a set of MUGL weights is (sizes,
// classes, skeleton, viewpoints, conventions) and where it came from, with its
// validation and JSON form. Plain value types; any code may use them (no
// LibTorch). Functions are thread-safe.
#ifndef MUGL_MOTION_MANIFEST_H_
#define MUGL_MOTION_MANIFEST_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

// The manifest format this build writes and reads.
inline constexpr int kManifestFormatVersion = 1;

// Network sizes (ARCHITECTURE.md): C, P, J, T, Z, K. Each must be positive.
struct ArchitectureSizes {
  int num_classes = 120;
  int num_people = 2;
  int num_joints = 24;
  int num_frames = 64;
  int latent_dim = 352;
  int num_components = 120;
};

// Where the weights came from.
struct Provenance {
  std::string kind;           // "imported" | "trained" | "random"
  std::string source_file;    // e.g. the imported .pt file; may be empty
  std::string source_sha256;  // empty or 64 lowercase hex digits
  nlohmann::json details;     // a JSON object (null is taken as {}): run
                              // flags, epoch, step, data checksum...
  std::string created_utc;    // e.g. "2024-05-01T12:00:00Z"; may be empty
};

struct Manifest {
  int format_version = kManifestFormatVersion;
  std::string model_version;  // e.g. "mugl-official-199"; non-empty,
                              // printable ASCII, <= 128 chars
  ArchitectureSizes sizes;
  std::vector<std::string> class_names;  // num_classes, non-empty UTF-8
  std::vector<int> class_num_people;     // num_classes, each 1..num_people
  std::vector<int> class_ntu_action;     // num_classes (each >= 1) or empty
  std::vector<float> rest_pose;          // num_joints*3, metres, finite
  std::vector<int> parents;       // num_joints; parents[0] == -1, 0 <= p[j] < j
  std::vector<float> viewpoints;  // num_viewpoints*6 (at least one), finite
  float length_threshold = 0.975f;  // in (0, 1)
  float fps = 7.5f;                 // frame rate of the native frames (> 0)
  Provenance provenance;

  int num_viewpoints() const { return static_cast<int>(viewpoints.size() / 6); }
};

// Checks every rule in the comments above. InvalidArgument whose message
// starts with the offending field, e.g. "manifest.parents[3]: ...".
absl::Status ValidateManifest(const Manifest& manifest);

// The manifest as a JSON object (keys as the field names, sizes and
// provenance nested). Floats are written so they read back bit-identical.
// Does not validate; strings that are not UTF-8 are replaced when dumped.
nlohmann::json ManifestToJson(const Manifest& manifest);

// Reads ManifestToJson's form. Every value is type-checked (an integer field
// refuses 1.5, a float field refuses "1"), unknown keys are ignored, missing
// required keys give one InvalidArgument naming them all; the result is then
// checked by ValidateManifest. Optional keys: class_ntu_action and, in
// provenance, everything but kind.
absl::StatusOr<Manifest> ManifestFromJson(const nlohmann::json& json);

// Parses manifest JSON text (UTF-8), refusing malformed text and nesting
// deeper than 64 levels (InvalidArgument), then ManifestFromJson.
absl::StatusOr<Manifest> ParseManifestJson(absl::string_view text);

// Whether `s` is well-formed UTF-8 (no overlong forms, surrogates or code
// points above U+10FFFF). Used for manifest strings and tensor names.
bool IsValidUtf8(absl::string_view s);

}  // namespace mugl

#endif  // MUGL_MOTION_MANIFEST_H_
