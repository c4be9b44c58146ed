#include "motion/export/npz_writer.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/types/span.h"
#include "motion/export/export_context.h"
#include "motion/export/frame_name.h"
#include "motion/export/json_writer.h"
#include "motion/export/motion_check.h"
#include "motion/frame.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/npy.h"

namespace mugl {
namespace {

template <typename T>
std::string Serialize(const char* dtype, const std::vector<int64_t>& shape,
                      const std::vector<T>& values) {
  return SerializeNpy(dtype, shape, values.data(), values.size() * sizeof(T));
}

}  // namespace

absl::StatusOr<std::vector<std::pair<std::string, std::string>>>
MotionsToNpzEntries(absl::Span<const Motion> motions,
                    const ExportContext& context) {
  absl::Status status = ValidateExportContext(context);
  if (!status.ok()) return status;
  for (const Motion& m : motions) {
    status = ValidateMotionForExport(m, context);
    if (!status.ok()) return status;
    if (m.frame != motions[0].frame) {
      return absl::InvalidArgumentError(absl::StrCat(
          "motion ", m.index, " is in the ", CoordinateFrameName(m.frame),
          " frame and motion ", motions[0].index, " in the ",
          CoordinateFrameName(motions[0].frame),
          "; one archive holds motions of one frame"));
    }
  }
  const CoordinateFrame frame =
      motions.empty() ? CoordinateFrame::kCamera : motions[0].frame;
  const Skeleton skeleton = frame == CoordinateFrame::kCamera
                                ? context.skeleton
                                : FlipSkeletonYUp(context.skeleton);
  const int64_t joints = skeleton.num_joints();
  const int64_t count = static_cast<int64_t>(motions.size());

  MotionJson meta = MotionJson::object();
  meta["schema"] = kMotionNpzSchema;
  meta["model_version"] = context.model_version;
  meta["frame"] = std::string(CoordinateFrameName(frame));
  meta["frame_description"] = std::string(CoordinateFrameDescription(frame));
  meta["units"] = "metres";
  meta["joint_names"] = context.joint_names;
  meta["motions"] = MotionJson::array();
  std::vector<int32_t> class_id, num_people, num_frames;
  std::vector<uint64_t> seed;
  std::vector<int64_t> index;
  std::vector<float> fps;
  std::vector<std::string> keys;
  for (size_t i = 0; i < motions.size(); ++i) {
    const Motion& m = motions[i];
    keys.push_back(absl::StrFormat("motion_%04d", i));
    class_id.push_back(m.class_id);
    num_people.push_back(m.num_people);
    num_frames.push_back(m.num_frames);
    seed.push_back(m.seed);
    index.push_back(m.index);
    fps.push_back(m.fps);
    MotionJson entry = MotionJson::object();
    entry["key"] = keys.back();
    entry["class_id"] = m.class_id;
    entry["class_name"] = ClassNameOf(m.class_id, context);
    entry["seed"] = m.seed;
    entry["index"] = m.index;
    entry["num_people"] = m.num_people;
    entry["num_frames"] = m.num_frames;
    entry["fps"] = m.fps;
    entry["has_rotations"] = !m.rotations.empty();
    meta["motions"].push_back(std::move(entry));
  }
  const std::string meta_text =
      meta.dump(-1, ' ', false, MotionJson::error_handler_t::replace);

  std::vector<std::pair<std::string, std::string>> entries;
  entries.emplace_back(
      "metadata", SerializeNpy("|u1", {static_cast<int64_t>(meta_text.size())},
                               meta_text.data(), meta_text.size()));
  std::vector<int32_t> parents(skeleton.parents.begin(),
                               skeleton.parents.end());
  entries.emplace_back("parents", Serialize("<i4", {joints}, parents));
  entries.emplace_back("rest_pose",
                       Serialize("<f4", {joints, 3}, skeleton.rest_pose));
  entries.emplace_back("class_id", Serialize("<i4", {count}, class_id));
  entries.emplace_back("seed", Serialize("<u8", {count}, seed));
  entries.emplace_back("index", Serialize("<i8", {count}, index));
  entries.emplace_back("num_people", Serialize("<i4", {count}, num_people));
  entries.emplace_back("num_frames", Serialize("<i4", {count}, num_frames));
  entries.emplace_back("fps", Serialize("<f4", {count}, fps));
  for (size_t i = 0; i < motions.size(); ++i) {
    const Motion& m = motions[i];
    const int64_t frames = m.num_frames, people = m.num_people;
    entries.emplace_back(
        keys[i] + "_joints",
        Serialize("<f4", {frames, people, joints, 3}, m.joints));
    entries.emplace_back(keys[i] + "_trajectory",
                         Serialize("<f4", {frames, people, 3}, m.trajectory));
    if (!m.rotations.empty()) {
      entries.emplace_back(
          keys[i] + "_rotations",
          Serialize("<f4", {frames, people, joints, 4}, m.rotations));
    }
  }
  for (const auto& [name, bytes] : entries) {
    if (bytes.empty()) {
      return absl::InternalError(
          absl::StrCat("npz export: could not serialise ", name));
    }
  }
  return entries;
}

absl::StatusOr<std::string> SerializeMotionsNpz(
    absl::Span<const Motion> motions, const ExportContext& context) {
  absl::StatusOr<std::vector<std::pair<std::string, std::string>>> entries =
      MotionsToNpzEntries(motions, context);
  if (!entries.ok()) return entries.status();
  return SerializeNpz(*entries);
}

}  // namespace mugl
