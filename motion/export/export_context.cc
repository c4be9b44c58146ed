#include "motion/export/export_context.h"

#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "motion/export/joint_names.h"
#include "motion/kinematics.h"
#include "motion/manifest.h"

namespace mugl {
namespace {

bool IsJointNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
         (c >= '0' && c <= '9') || c == '_';
}

}  // namespace

absl::StatusOr<ExportContext> ExportContextFromManifest(
    const Manifest& manifest) {
  absl::StatusOr<Skeleton> skeleton =
      MakeSkeleton(manifest.rest_pose, manifest.parents);
  if (!skeleton.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest skeleton: ", skeleton.status().message()));
  }
  if (skeleton->num_joints() != kMuglNumJoints) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest skeleton has ", skeleton->num_joints(),
                     " joints; the exporters name ", kMuglNumJoints));
  }
  ExportContext context;
  context.class_names = manifest.class_names;
  context.joint_names = MuglJointNames();
  context.skeleton = *std::move(skeleton);
  context.model_version = manifest.model_version;
  return context;
}

absl::Status ValidateExportContext(const ExportContext& context) {
  const Skeleton& skeleton = context.skeleton;
  const int joints = skeleton.num_joints();
  if (joints < 1 || joints > kMaxJoints) {
    return absl::InvalidArgumentError(
        absl::StrCat("export context: skeleton has ", joints, " joints"));
  }
  if (skeleton.rest_pose.size() != static_cast<size_t>(joints) * 3 ||
      skeleton.offsets.size() != static_cast<size_t>(joints) * 3) {
    return absl::InvalidArgumentError(
        "export context: skeleton rest pose or offsets have the wrong size "
        "(make it with MakeSkeleton)");
  }
  for (int j = 0; j < joints; ++j) {
    const int p = skeleton.parents[j];
    if ((j == 0 && p != -1) || (j > 0 && (p < 0 || p >= j))) {
      return absl::InvalidArgumentError(
          absl::StrCat("export context: skeleton parents[", j, "] = ", p));
    }
    for (int k = 0; k < 3; ++k) {
      const float want = skeleton.rest_pose[j * 3 + k] -
                         (p < 0 ? 0.0f : skeleton.rest_pose[p * 3 + k]);
      if (!std::isfinite(want) || skeleton.offsets[j * 3 + k] != want) {
        return absl::InvalidArgumentError(absl::StrCat(
            "export context: skeleton offsets[", j,
            "] do not match the rest pose (make it with MakeSkeleton)"));
      }
    }
  }
  if (context.joint_names.size() != static_cast<size_t>(joints)) {
    return absl::InvalidArgumentError(
        absl::StrCat("export context: ", context.joint_names.size(),
                     " joint names for ", joints, " joints"));
  }
  std::set<std::string> seen;
  for (size_t j = 0; j < context.joint_names.size(); ++j) {
    const std::string& name = context.joint_names[j];
    bool ok = !name.empty();
    for (char c : name) ok = ok && IsJointNameChar(c);
    if (!ok) {
      return absl::InvalidArgumentError(
          absl::StrCat("export context: joint_names[", j, "] = \"", name,
                       "\" is not a non-empty [A-Za-z0-9_] name"));
    }
    if (!seen.insert(name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("export context: joint name \"", name, "\" repeats"));
    }
  }
  return absl::OkStatus();
}

std::string ClassNameOf(int class_id, const ExportContext& context) {
  if (class_id >= 0 &&
      static_cast<size_t>(class_id) < context.class_names.size()) {
    return context.class_names[class_id];
  }
  return absl::StrCat("class_", class_id);
}

}  // namespace mugl
