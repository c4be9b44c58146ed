#include "client/cli/motion_conversion.h"

#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "motion/kinematics.h"

namespace mugl::client {
namespace {

std::vector<float> Floats(const google::protobuf::RepeatedField<float>& from) {
  return std::vector<float>(from.begin(), from.end());
}

absl::Status CheckSize(const char* field, int actual, int64_t want) {
  if (actual == want) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      "motion ", field, ": ", actual, " values where ", want, " belong"));
}

}  // namespace

absl::StatusOr<Motion> MotionFromProto(const v1::Motion& message) {
  if (message.num_people() < 1 || message.num_people() > 2 ||
      message.num_frames() < 1 || message.num_joints() < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "motion ", message.index(), ": ", message.num_people(), " people, ",
        message.num_frames(), " frames, ", message.num_joints(), " joints"));
  }
  const int64_t people_frames =
      static_cast<int64_t>(message.num_frames()) * message.num_people();
  if (absl::Status s = CheckSize("joints", message.joints_size(),
                                 people_frames * message.num_joints() * 3);
      !s.ok()) {
    return s;
  }
  if (absl::Status s =
          CheckSize("trajectory", message.trajectory_size(), people_frames * 3);
      !s.ok()) {
    return s;
  }
  if (message.rotations_size() != 0) {
    if (absl::Status s = CheckSize("rotations", message.rotations_size(),
                                   people_frames * message.num_joints() * 4);
        !s.ok()) {
      return s;
    }
  }
  Motion motion;
  motion.index = message.index();
  motion.seed = message.seed();
  motion.class_id = message.class_id();
  motion.num_people = message.num_people();
  motion.num_frames = message.num_frames();
  motion.fps = message.fps();
  motion.frame = message.frame() == v1::COORDINATE_FRAME_Y_UP_CENTERED
                     ? CoordinateFrame::kYUpCentered
                     : CoordinateFrame::kCamera;
  motion.viewpoint = message.viewpoint();
  motion.upsampled = message.upsampled();
  motion.joints = Floats(message.joints());
  motion.trajectory = Floats(message.trajectory());
  motion.rotations = Floats(message.rotations());
  return motion;
}

absl::StatusOr<ExportContext> ExportContextFromModelInfo(
    const v1::ModelInfo& info) {
  ExportContext context;
  for (int i = 0; i < info.actions_size(); ++i) {
    if (info.actions(i).id() != i) {
      return absl::InvalidArgumentError(
          absl::StrCat("model info: actions[", i, "] has id ",
                       info.actions(i).id(), " (want ids in order)"));
    }
    context.class_names.push_back(info.actions(i).name());
  }
  absl::StatusOr<Skeleton> skeleton = MakeSkeleton(
      Floats(info.rest_pose()),
      std::vector<int>(info.parents().begin(), info.parents().end()));
  if (!skeleton.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("model info skeleton: ", skeleton.status().message()));
  }
  if (info.joint_names_size() != skeleton->num_joints()) {
    return absl::InvalidArgumentError(
        absl::StrCat("model info: ", info.joint_names_size(),
                     " joint names for ", skeleton->num_joints(), " joints"));
  }
  context.joint_names.assign(info.joint_names().begin(),
                             info.joint_names().end());
  context.skeleton = *std::move(skeleton);
  context.model_version = info.model_version();
  return context;
}

}  // namespace mugl::client
