#include "server/core/proto_conversion.h"

#include <cstring>
#include <string>
#include <vector>

#include "absl/time/time.h"
#include "motion/kinematics.h"

namespace mugl::server {
namespace {

void CopyFloats(const std::vector<float>& from,
                google::protobuf::RepeatedField<float>* to) {
  to->Resize(static_cast<int>(from.size()), 0.0f);
  if (!from.empty()) {
    std::memcpy(to->mutable_data(), from.data(), from.size() * sizeof(float));
  }
}

v1::CoordinateFrame FrameToProto(CoordinateFrame frame) {
  return frame == CoordinateFrame::kYUpCentered
             ? v1::COORDINATE_FRAME_Y_UP_CENTERED
             : v1::COORDINATE_FRAME_CAMERA;
}

void ActionToProto(const Manifest& manifest, int id, v1::Action* out) {
  out->set_id(id);
  out->set_name(manifest.class_names[id]);
  out->set_num_people(manifest.class_num_people[id]);
  if (static_cast<size_t>(id) < manifest.class_ntu_action.size()) {
    out->set_ntu_action(manifest.class_ntu_action[id]);
  }
}

}  // namespace

void MotionToProto(const Motion& motion, const LoadedModel& model,
                   int viewpoint, const OutputOptions& options,
                   v1::Motion* out) {
  const Manifest& manifest = model.manifest();
  out->Clear();
  out->set_index(motion.index);
  out->set_class_id(motion.class_id);
  out->set_class_name(manifest.class_names[motion.class_id]);
  out->set_num_people(motion.num_people);
  out->set_num_frames(motion.num_frames);
  out->set_fps(motion.fps);
  out->set_num_joints(manifest.sizes.num_joints);
  CopyFloats(motion.joints, out->mutable_joints());
  CopyFloats(motion.trajectory, out->mutable_trajectory());
  CopyFloats(motion.rotations, out->mutable_rotations());
  out->set_frame(FrameToProto(motion.frame));
  out->set_seed(motion.seed);
  out->set_viewpoint(viewpoint);
  out->set_upsampled(options.upsample);
  out->set_model_version(model.checkpoint_id());
  out->set_model(model.name);
  out->set_version(model.version);
}

void ActionsToProto(const LoadedModel& model, v1::ListActionsResponse* out) {
  const Manifest& manifest = model.manifest();
  out->Clear();
  for (int id = 0; id < manifest.sizes.num_classes; ++id) {
    ActionToProto(manifest, id, out->add_actions());
  }
  out->set_model_version(model.checkpoint_id());
  out->set_model(model.name);
  out->set_version(model.version);
}

void ModelInfoToProto(const LoadedModel& model,
                      const std::vector<std::string>& labels,
                      v1::ModelInfo* out) {
  const Manifest& manifest = model.manifest();
  out->Clear();
  out->set_model_version(manifest.model_version);
  out->set_content_sha256(model.generator->content_checksum());
  v1::Provenance* provenance = out->mutable_provenance();
  provenance->set_kind(manifest.provenance.kind);
  provenance->set_source_file(manifest.provenance.source_file);
  provenance->set_source_sha256(manifest.provenance.source_sha256);
  provenance->set_details_json(
      manifest.provenance.details.is_null()
          ? std::string("{}")
          : manifest.provenance.details.dump(
                -1, ' ', false, nlohmann::json::error_handler_t::replace));
  provenance->set_created_utc(manifest.provenance.created_utc);
  v1::ArchitectureSizes* sizes = out->mutable_sizes();
  sizes->set_num_classes(manifest.sizes.num_classes);
  sizes->set_num_people(manifest.sizes.num_people);
  sizes->set_num_joints(manifest.sizes.num_joints);
  sizes->set_num_frames(manifest.sizes.num_frames);
  sizes->set_latent_dim(manifest.sizes.latent_dim);
  sizes->set_num_components(manifest.sizes.num_components);
  out->set_fps(manifest.fps);
  out->set_length_threshold(manifest.length_threshold);
  out->set_num_viewpoints(manifest.num_viewpoints());
  for (int j = 0; j < manifest.sizes.num_joints; ++j) {
    out->add_joint_names(j < kMuglNumJoints ? kMuglJointNames[j]
                                            : "joint_" + std::to_string(j));
  }
  for (int parent : manifest.parents) out->add_parents(parent);
  CopyFloats(manifest.rest_pose, out->mutable_rest_pose());
  for (int id = 0; id < manifest.sizes.num_classes; ++id) {
    ActionToProto(manifest, id, out->add_actions());
  }
  out->set_checkpoint_path(model.checkpoint_path);
  out->set_loaded_utc(absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", model.loaded_at,
                                       absl::UTCTimeZone()));
  out->set_model(model.name);
  out->set_version(model.version);
  for (const std::string& label : labels) out->add_labels(label);
}

v1::ModelVersionState VersionStateToProto(VersionState state) {
  switch (state) {
    case VersionState::kLoading:
      return v1::MODEL_VERSION_STATE_LOADING;
    case VersionState::kAvailable:
      return v1::MODEL_VERSION_STATE_AVAILABLE;
    case VersionState::kUnloading:
      return v1::MODEL_VERSION_STATE_UNLOADING;
    case VersionState::kFailed:
      return v1::MODEL_VERSION_STATE_FAILED;
  }
  return v1::MODEL_VERSION_STATE_UNSPECIFIED;
}

void ModelsToProto(const RegistrySnapshot& snapshot,
                   v1::ListModelsResponse* out) {
  out->Clear();
  out->set_default_model(snapshot.default_model);
  for (const ModelStatusSnapshot& model : snapshot.models) {
    v1::ModelStatus* status = out->add_models();
    status->set_name(model.name);
    status->set_default_version(model.default_version);
    for (const auto& [label, version] : model.labels) {
      (*status->mutable_labels())[label] = version;
    }
    for (const auto& [label, version] : model.pending_labels) {
      (*status->mutable_pending_labels())[label] = version;
    }
    for (const VersionStatus& version : model.versions) {
      v1::ModelVersionStatus* out_version = status->add_versions();
      out_version->set_version(version.version);
      out_version->set_state(VersionStateToProto(version.state));
      out_version->set_error(version.error);
      out_version->set_model_version(version.checkpoint_id);
      out_version->set_content_sha256(version.content_sha256);
      out_version->set_checkpoint_path(version.checkpoint_path);
      for (const std::string& label : version.labels) {
        out_version->add_labels(label);
      }
    }
  }
}

}  // namespace mugl::server
