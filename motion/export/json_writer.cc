#include "motion/export/json_writer.h"

#include <cstddef>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/export/frame_name.h"
#include "motion/export/motion_check.h"
#include "motion/frame.h"
#include "motion/kinematics.h"
#include "motion/motion.h"

namespace mugl {
namespace {

// values[offset .. offset + width) as a JSON array.
MotionJson Vector(const std::vector<float>& values, size_t offset,
                  size_t width) {
  MotionJson out = MotionJson::array();
  for (size_t k = 0; k < width; ++k) out.push_back(values[offset + k]);
  return out;
}

// `values` (frames x people x items x width, or frames x people x width if
// items == 0) as nested arrays.
MotionJson Nested(const std::vector<float>& values, int frames, int people,
                  int items, int width) {
  MotionJson out = MotionJson::array();
  size_t offset = 0;
  for (int t = 0; t < frames; ++t) {
    MotionJson frame = MotionJson::array();
    for (int p = 0; p < people; ++p) {
      if (items == 0) {
        frame.push_back(Vector(values, offset, width));
        offset += width;
        continue;
      }
      MotionJson person = MotionJson::array();
      for (int j = 0; j < items; ++j) {
        person.push_back(Vector(values, offset, width));
        offset += width;
      }
      frame.push_back(std::move(person));
    }
    out.push_back(std::move(frame));
  }
  return out;
}

}  // namespace

absl::StatusOr<MotionJson> MotionToJson(const Motion& motion,
                                        const ExportContext& context) {
  absl::Status status = ValidateExportContext(context);
  if (!status.ok()) return status;
  status = ValidateMotionForExport(motion, context);
  if (!status.ok()) return status;

  const int joints = context.skeleton.num_joints();
  const Skeleton skeleton = motion.frame == CoordinateFrame::kCamera
                                ? context.skeleton
                                : FlipSkeletonYUp(context.skeleton);
  MotionJson doc = MotionJson::object();
  doc["schema"] = kMotionJsonSchema;
  doc["model_version"] = context.model_version;
  doc["class_id"] = motion.class_id;
  doc["class_name"] = ClassNameOf(motion.class_id, context);
  doc["seed"] = motion.seed;
  doc["index"] = motion.index;
  doc["num_people"] = motion.num_people;
  doc["num_frames"] = motion.num_frames;
  doc["fps"] = motion.fps;
  doc["frame"] = std::string(CoordinateFrameName(motion.frame));
  doc["frame_description"] =
      std::string(CoordinateFrameDescription(motion.frame));
  doc["units"] = "metres";
  doc["joint_names"] = context.joint_names;
  doc["parents"] = skeleton.parents;
  doc["rest_pose"] = Nested(skeleton.rest_pose, 1, 1, joints, 3)[0][0];
  doc["joints"] =
      Nested(motion.joints, motion.num_frames, motion.num_people, joints, 3);
  doc["trajectory"] =
      Nested(motion.trajectory, motion.num_frames, motion.num_people, 0, 3);
  if (!motion.rotations.empty()) {
    doc["rotations"] = Nested(motion.rotations, motion.num_frames,
                              motion.num_people, joints, 4);
  }
  return doc;
}

absl::StatusOr<std::string> MotionJsonText(const Motion& motion,
                                           const ExportContext& context) {
  absl::StatusOr<MotionJson> doc = MotionToJson(motion, context);
  if (!doc.ok()) return doc.status();
  // Invalid UTF-8 (e.g. in a class name) is replaced rather than thrown on.
  std::string text =
      doc->dump(-1, ' ', false, MotionJson::error_handler_t::replace);
  text.push_back('\n');
  return text;
}

}  // namespace mugl
