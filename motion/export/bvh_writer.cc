#include "motion/export/bvh_writer.h"

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "motion/export/euler.h"
#include "motion/export/export_context.h"
#include "motion/export/file_stem.h"
#include "motion/export/motion_check.h"
#include "motion/export/yup_motion.h"
#include "motion/frame.h"
#include "motion/kinematics.h"
#include "motion/motion.h"

namespace mugl {
namespace {

// Children of every joint, in increasing joint order.
std::vector<std::vector<int>> Children(const Skeleton& skeleton) {
  std::vector<std::vector<int>> children(skeleton.num_joints());
  for (int j = 1; j < skeleton.num_joints(); ++j) {
    children[skeleton.parents[j]].push_back(j);
  }
  return children;
}

void AppendOffset(std::string* out, const std::string& indent, double x,
                  double y, double z) {
  absl::StrAppendFormat(out, "%sOFFSET %.6f %.6f %.6f\n", indent, x, y, z);
}

// Writes joint `j` and its subtree; appends the joints in file (depth-first)
// order to `order`.
void AppendJoint(const Skeleton& skeleton,
                 const std::vector<std::vector<int>>& children,
                 const std::vector<std::string>& names, int j, int depth,
                 std::string* out, std::vector<int>* order) {
  const std::string indent(depth, '\t');
  const std::string inner(depth + 1, '\t');
  order->push_back(j);
  if (j == 0) {
    absl::StrAppend(out, indent, "ROOT ", names[j], "\n", indent, "{\n");
    AppendOffset(out, inner, 0, 0, 0);
    absl::StrAppend(out, inner,
                    "CHANNELS 6 Xposition Yposition Zposition Zrotation "
                    "Xrotation Yrotation\n");
  } else {
    absl::StrAppend(out, indent, "JOINT ", names[j], "\n", indent, "{\n");
    const float* o = skeleton.offsets.data() + j * 3;
    AppendOffset(out, inner, o[0], o[1], o[2]);
    absl::StrAppend(out, inner, "CHANNELS 3 Zrotation Xrotation Yrotation\n");
  }
  if (children[j].empty()) {
    // A leaf: an end site continuing its own bone by half its length (the
    // root alone gets a short bone straight up).
    const float* o = skeleton.offsets.data() + j * 3;
    double e[3] = {0.5 * o[0], 0.5 * o[1], 0.5 * o[2]};
    if (j == 0 || std::hypot(e[0], e[1], e[2]) < 1e-4) {
      e[0] = 0;
      e[1] = 0.05;
      e[2] = 0;
    }
    absl::StrAppend(out, inner, "End Site\n", inner, "{\n");
    AppendOffset(out, inner + "\t", e[0], e[1], e[2]);
    absl::StrAppend(out, inner, "}\n");
  }
  for (int child : children[j]) {
    AppendJoint(skeleton, children, names, child, depth + 1, out, order);
  }
  absl::StrAppend(out, indent, "}\n");
}

}  // namespace

absl::StatusOr<std::string> MotionToBvh(const Motion& motion,
                                        const ExportContext& context,
                                        int person) {
  absl::Status status = ValidateExportContext(context);
  if (!status.ok()) return status;
  status = ValidateMotionForExport(motion, context);
  if (!status.ok()) return status;
  if (person < 0 || person >= motion.num_people) {
    return absl::InvalidArgumentError(
        absl::StrCat("motion ", motion.index, ": person ", person,
                     " out of range (", motion.num_people, " people)"));
  }
  status = RequireRotations(motion, "BVH");
  if (!status.ok()) return status;
  absl::StatusOr<Motion> yup = MotionInYUp(motion, context);
  if (!yup.ok()) return yup.status();
  // The hierarchy keeps the rest pose's own orientation (for MUGL, SMPL-X's
  // upright y-up T-pose), so the file's rest pose stands upright. With
  // F = diag(1, -1, -1) and y-up offsets F o_j, FK of (offsets o_j, root
  // rotation R_0 F, other rotations F R_j F) gives the same joints as FK of
  // (F o_j, R_j) for the y-up local rotations R_j.
  const Skeleton& skeleton = context.skeleton;
  const Skeleton yup_skeleton = FlipSkeletonYUp(context.skeleton);
  const int joints = skeleton.num_joints();
  const int people = yup->num_people;

  std::string out = "HIERARCHY\n";
  std::vector<int> order;
  AppendJoint(skeleton, Children(skeleton), context.joint_names, 0, 0, &out,
              &order);
  absl::StrAppend(&out, "MOTION\nFrames: ", yup->num_frames, "\n");
  absl::StrAppendFormat(&out, "Frame Time: %.8f\n", 1.0 / yup->fps);
  for (int t = 0; t < yup->num_frames; ++t) {
    const size_t slot = static_cast<size_t>(t) * people + person;
    const float* trajectory = yup->trajectory.data() + slot * 3;
    const float* rest_root = yup_skeleton.rest_pose.data();
    absl::StrAppendFormat(&out, "%.6f %.6f %.6f",
                          double{rest_root[0]} + trajectory[0],
                          double{rest_root[1]} + trajectory[1],
                          double{rest_root[2]} + trajectory[2]);
    for (int j : order) {
      double r9[9], zxy[3];
      QuaternionToRotmatF64(yup->rotations.data() + (slot * joints + j) * 4,
                            r9);
      if (j == 0) {
        // R F: negate the second and third columns.
        for (int row = 0; row < 3; ++row) {
          r9[row * 3 + 1] = -r9[row * 3 + 1];
          r9[row * 3 + 2] = -r9[row * 3 + 2];
        }
      } else {
        // F R F: negate the entries with exactly one index 0.
        r9[1] = -r9[1];
        r9[2] = -r9[2];
        r9[3] = -r9[3];
        r9[6] = -r9[6];
      }
      RotmatToEulerZXY(r9, zxy);
      absl::StrAppendFormat(&out, " %.6f %.6f %.6f", zxy[0], zxy[1], zxy[2]);
    }
    out.push_back('\n');
  }
  return out;
}

std::vector<std::string> BvhFileNames(const Motion& motion,
                                      const ExportContext& context) {
  const std::string stem = MotionFileStem(motion, context);
  if (motion.num_people <= 1) return {stem + ".bvh"};
  std::vector<std::string> names;
  for (int p = 0; p < motion.num_people; ++p) {
    names.push_back(absl::StrCat(stem, "_p", p + 1, ".bvh"));
  }
  return names;
}

}  // namespace mugl
