#include "motion/export/gltf_writer.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "motion/body/body_shape.h"
#include "motion/export/body_mesh.h"
#include "motion/export/bone_mesh.h"
#include "motion/export/export_context.h"
#include "motion/export/file_stem.h"
#include "motion/export/frame_name.h"
#include "motion/export/html_template.h"
#include "motion/export/motion_check.h"
#include "motion/export/yup_motion.h"
#include "motion/frame.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

using tinygltf::Value;

// Appends typed arrays to the model's one buffer, each as its own buffer view
// starting on a 4-byte boundary, and describes them with accessors.
class BufferWriter {
 public:
  explicit BufferWriter(tinygltf::Model* model) : model_(model) {
    model_->buffers.emplace_back();
  }

  // `values` as `count` elements of `type` (TINYGLTF_TYPE_*), float.
  // `bounds`: write min and max (required for positions and animation
  // inputs).
  int AddFloats(const std::vector<float>& values, int type, int width,
                int target, bool bounds) {
    const int view =
        AddView(values.data(), values.size() * sizeof(float), target);
    tinygltf::Accessor accessor;
    accessor.bufferView = view;
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    accessor.type = type;
    accessor.count = values.size() / width;
    if (bounds) {
      accessor.minValues.assign(width, std::numeric_limits<double>::max());
      accessor.maxValues.assign(width, std::numeric_limits<double>::lowest());
      for (size_t i = 0; i < values.size(); ++i) {
        const size_t k = i % width;
        accessor.minValues[k] =
            std::min<double>(accessor.minValues[k], values[i]);
        accessor.maxValues[k] =
            std::max<double>(accessor.maxValues[k], values[i]);
      }
    }
    return AddAccessor(std::move(accessor));
  }

  // Skinning joint indices, four unsigned bytes per vertex.
  int AddJoints(const std::vector<uint8_t>& values) {
    tinygltf::Accessor accessor;
    accessor.bufferView =
        AddView(values.data(), values.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    accessor.type = TINYGLTF_TYPE_VEC4;
    accessor.count = values.size() / 4;
    return AddAccessor(std::move(accessor));
  }

  // Triangle indices, unsigned int.
  int AddIndices(const std::vector<uint32_t>& values) {
    tinygltf::Accessor accessor;
    accessor.bufferView =
        AddView(values.data(), values.size() * sizeof(uint32_t),
                TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    accessor.type = TINYGLTF_TYPE_SCALAR;
    accessor.count = values.size();
    return AddAccessor(std::move(accessor));
  }

  // Triangle indices, unsigned short.
  int AddIndices(const std::vector<uint16_t>& values) {
    tinygltf::Accessor accessor;
    accessor.bufferView =
        AddView(values.data(), values.size() * sizeof(uint16_t),
                TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    accessor.type = TINYGLTF_TYPE_SCALAR;
    accessor.count = values.size();
    return AddAccessor(std::move(accessor));
  }

 private:
  int AddView(const void* data, size_t bytes, int target) {
    std::vector<unsigned char>& buffer = model_->buffers[0].data;
    const size_t offset = buffer.size();
    const unsigned char* begin = static_cast<const unsigned char*>(data);
    buffer.insert(buffer.end(), begin, begin + bytes);
    buffer.resize((buffer.size() + 3) / 4 * 4, 0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = offset;
    view.byteLength = bytes;
    view.target = target;  // 0: not a vertex or index buffer
    model_->bufferViews.push_back(std::move(view));
    return static_cast<int>(model_->bufferViews.size()) - 1;
  }

  int AddAccessor(tinygltf::Accessor accessor) {
    model_->accessors.push_back(std::move(accessor));
    return static_cast<int>(model_->accessors.size()) - 1;
  }

  tinygltf::Model* model_;
};

// An sRGB byte as a linear colour component (glTF colour factors are
// linear).
double SrgbToLinear(unsigned char byte) {
  const double c = byte / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// The material of person `person` (0-based): the HTML viewer's colour.
tinygltf::Material PersonMaterial(int person) {
  const unsigned char* rgb = kHtmlPersonRgb[person % 2];
  tinygltf::Material material;
  material.name = absl::StrCat("person_", person + 1);
  material.pbrMetallicRoughness.baseColorFactor = {
      SrgbToLinear(rgb[0]), SrgbToLinear(rgb[1]), SrgbToLinear(rgb[2]), 1.0};
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 0.8;
  return material;
}

// The motion's metadata for the scene's extras (docs/formats.md).
Value MotionExtras(const Motion& motion, const ExportContext& context) {
  Value::Object extras;
  extras["model_version"] = Value(context.model_version);
  extras["class_id"] = Value(motion.class_id);
  extras["class_name"] = Value(ClassNameOf(motion.class_id, context));
  // A decimal string: 64-bit seeds do not survive JavaScript's numbers.
  extras["seed"] = Value(absl::StrCat(motion.seed));
  extras["index"] =
      motion.index >= 0 && motion.index <= std::numeric_limits<int>::max()
          ? Value(static_cast<int>(motion.index))
          : Value(static_cast<double>(motion.index));
  extras["viewpoint"] = Value(motion.viewpoint);
  extras["upsampled"] = Value(motion.upsampled);
  extras["fps"] = Value(static_cast<double>(motion.fps));
  extras["num_people"] = Value(motion.num_people);
  extras["num_frames"] = Value(motion.num_frames);
  extras["frame"] =
      Value(std::string(CoordinateFrameName(CoordinateFrame::kYUpCentered)));
  extras["units"] = Value(std::string("metres"));
  if (context.body != nullptr) {
    // The body model's file name (not its folder) and the fit's residual.
    const std::string& source = context.body->model_source;
    const size_t slash = source.find_last_of('/');
    extras["body_model"] =
        Value(slash == std::string::npos ? source : source.substr(slash + 1));
    extras["num_betas"] = Value(static_cast<int>(context.body->betas.size()));
    extras["fit_rms_m"] = Value(context.body->fit_rms_m);
    extras["fit_max_m"] = Value(context.body->fit_max_m);
  }
  return Value(std::move(extras));
}

// The rotations of joint `joint` of person `person` over all frames, as
// glTF quaternions (x, y, z, w), normalised, each in the hemisphere of the
// one before so that interpolation takes the short way.
std::vector<float> RotationTrack(const Motion& yup, int joints, int person,
                                 int joint) {
  std::vector<float> out;
  out.reserve(static_cast<size_t>(yup.num_frames) * 4);
  double previous[4] = {0, 0, 0, 1};
  for (int t = 0; t < yup.num_frames; ++t) {
    const size_t slot = static_cast<size_t>(t) * yup.num_people + person;
    const float* wxyz = yup.rotations.data() + (slot * joints + joint) * 4;
    double q[4] = {wxyz[1], wxyz[2], wxyz[3], wxyz[0]};
    const double norm =
        std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double dot = q[0] * previous[0] + q[1] * previous[1] +
                       q[2] * previous[2] + q[3] * previous[3];
    const double scale = (dot < 0 ? -1.0 : 1.0) / norm;
    for (int k = 0; k < 4; ++k) {
      q[k] *= scale;
      previous[k] = q[k];
      out.push_back(static_cast<float>(q[k]));
    }
  }
  return out;
}

// The mesh primitive's attributes and indices: the tapered boxes, or the
// user's body when there is one.
void AddMeshData(const BoneMesh* boxes, const BodyMesh* body,
                 BufferWriter* buffer, tinygltf::Primitive* primitive) {
  const std::vector<float>& positions =
      body != nullptr ? body->positions : boxes->positions;
  const std::vector<float>& normals =
      body != nullptr ? body->normals : boxes->normals;
  primitive->attributes["POSITION"] = buffer->AddFloats(
      positions, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  primitive->attributes["NORMAL"] = buffer->AddFloats(
      normals, TINYGLTF_TYPE_VEC3, 3, TINYGLTF_TARGET_ARRAY_BUFFER, false);
  if (body == nullptr) {
    primitive->attributes["JOINTS_0"] = buffer->AddJoints(boxes->joints);
    primitive->attributes["WEIGHTS_0"] =
        buffer->AddFloats(boxes->weights, TINYGLTF_TYPE_VEC4, 4,
                          TINYGLTF_TARGET_ARRAY_BUFFER, false);
    primitive->indices = buffer->AddIndices(boxes->indices);
    return;
  }
  const size_t per_set = static_cast<size_t>(body->num_vertices()) * 4;
  for (int set = 0; set < body->num_sets; ++set) {
    const std::vector<uint8_t> joints(
        body->joints.begin() + set * per_set,
        body->joints.begin() + (set + 1) * per_set);
    const std::vector<float> weights(
        body->weights.begin() + set * per_set,
        body->weights.begin() + (set + 1) * per_set);
    primitive->attributes[absl::StrCat("JOINTS_", set)] =
        buffer->AddJoints(joints);
    primitive->attributes[absl::StrCat("WEIGHTS_", set)] = buffer->AddFloats(
        weights, TINYGLTF_TYPE_VEC4, 4, TINYGLTF_TARGET_ARRAY_BUFFER, false);
  }
  if (body->num_vertices() <= 0xffff) {
    const std::vector<uint16_t> indices(body->indices.begin(),
                                        body->indices.end());
    primitive->indices = buffer->AddIndices(indices);
  } else {
    primitive->indices = buffer->AddIndices(body->indices);
  }
}

// Adds person `person`'s nodes, skin, mesh, material and animation channels.
// `yup_skeleton` gives the motion's root positions; `yup_bind` (the same, or
// the user's body's rest joints flipped alike) the joints' rest translations
// and the bind pose; the mesh is `boxes` or, if not null, `body`.
void AddPerson(const Motion& yup, const Skeleton& yup_skeleton,
               const Skeleton& yup_bind, const ExportContext& context,
               const BoneMesh* boxes, const BodyMesh* body, int time_accessor,
               int person, BufferWriter* buffer, tinygltf::Model* model) {
  const int joints = yup_skeleton.num_joints();
  const std::string name = absl::StrCat("person_", person + 1);
  const int group = static_cast<int>(model->nodes.size());
  const int first_joint = group + 1;
  const int body_node = first_joint + joints;

  tinygltf::Node group_node;
  group_node.name = name;
  group_node.children = {first_joint};
  model->nodes.push_back(std::move(group_node));
  std::vector<std::vector<int>> children(joints);
  for (int j = 1; j < joints; ++j) {
    children[yup_skeleton.parents[j]].push_back(first_joint + j);
  }
  for (int j = 0; j < joints; ++j) {
    tinygltf::Node node;
    node.name = context.joint_names[j];
    const float* offset = yup_bind.offsets.data() + j * 3;
    node.translation = {offset[0], offset[1], offset[2]};
    node.children = children[j];
    model->nodes.push_back(std::move(node));
  }

  // Rest transforms are pure translations to the rest joints, so each
  // inverse bind matrix is the translation by minus the rest joint
  // (column-major).
  std::vector<float> inverse_bind(static_cast<size_t>(joints) * 16, 0.0f);
  for (int j = 0; j < joints; ++j) {
    float* m = inverse_bind.data() + j * 16;
    m[0] = m[5] = m[10] = m[15] = 1.0f;
    for (int k = 0; k < 3; ++k) m[12 + k] = -yup_bind.rest_pose[j * 3 + k];
  }
  tinygltf::Skin skin;
  skin.name = name;
  skin.skeleton = first_joint;
  for (int j = 0; j < joints; ++j) skin.joints.push_back(first_joint + j);
  skin.inverseBindMatrices =
      buffer->AddFloats(inverse_bind, TINYGLTF_TYPE_MAT4, 16, 0, false);
  const int skin_index = static_cast<int>(model->skins.size());
  model->skins.push_back(std::move(skin));

  model->materials.push_back(PersonMaterial(person));
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.material = static_cast<int>(model->materials.size()) - 1;
  AddMeshData(boxes, body, buffer, &primitive);
  tinygltf::Mesh mesh;
  mesh.name = name + "_body";
  mesh.primitives.push_back(std::move(primitive));
  model->meshes.push_back(std::move(mesh));

  tinygltf::Node body_mesh_node;
  body_mesh_node.name = name + "_body";
  body_mesh_node.mesh = static_cast<int>(model->meshes.size()) - 1;
  body_mesh_node.skin = skin_index;
  model->nodes.push_back(std::move(body_mesh_node));
  model->scenes[0].nodes.push_back(group);
  model->scenes[0].nodes.push_back(body_node);

  // The animation: the root's absolute translation, every joint's rotation.
  tinygltf::Animation& animation = model->animations[0];
  auto add_channel = [&](int node, const char* path, int output) {
    tinygltf::AnimationSampler sampler;
    sampler.input = time_accessor;
    sampler.output = output;
    sampler.interpolation = "LINEAR";
    animation.samplers.push_back(std::move(sampler));
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(animation.samplers.size()) - 1;
    channel.target_node = node;
    channel.target_path = path;
    animation.channels.push_back(std::move(channel));
  };
  std::vector<float> root(static_cast<size_t>(yup.num_frames) * 3);
  for (int t = 0; t < yup.num_frames; ++t) {
    const size_t slot = static_cast<size_t>(t) * yup.num_people + person;
    for (int k = 0; k < 3; ++k) {
      root[t * 3 + k] =
          yup_skeleton.rest_pose[k] + yup.trajectory[slot * 3 + k];
    }
  }
  add_channel(first_joint, "translation",
              buffer->AddFloats(root, TINYGLTF_TYPE_VEC3, 3, 0, false));
  for (int j = 0; j < joints; ++j) {
    add_channel(first_joint + j, "rotation",
                buffer->AddFloats(RotationTrack(yup, joints, person, j),
                                  TINYGLTF_TYPE_VEC4, 4, 0, false));
  }
}

absl::StatusOr<tinygltf::Model> BuildModel(const Motion& motion,
                                           const ExportContext& context) {
  MUGL_RETURN_IF_ERROR(ValidateExportContext(context));
  MUGL_RETURN_IF_ERROR(ValidateMotionForExport(motion, context));
  MUGL_RETURN_IF_ERROR(RequireRotations(motion, "glTF"));
  if (motion.num_frames < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "motion ", motion.index, ": glTF needs at least one frame"));
  }
  if (context.skeleton.num_joints() > 255) {
    return absl::InvalidArgumentError(
        "glTF export: more joints than a byte indexes");
  }
  MUGL_ASSIGN_OR_RETURN(const Motion yup, MotionInYUp(motion, context));
  const Skeleton yup_skeleton = FlipSkeletonYUp(context.skeleton);

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "mugl-serve";
  model.scenes.emplace_back();
  model.scenes[0].name = MotionFileStem(motion, context);
  model.scenes[0].extras = MotionExtras(motion, context);
  model.defaultScene = 0;
  model.animations.emplace_back();
  model.animations[0].name = MotionFileStem(motion, context);

  BufferWriter buffer(&model);
  std::vector<float> times(yup.num_frames);
  for (int t = 0; t < yup.num_frames; ++t) {
    times[t] = static_cast<float>(t / static_cast<double>(yup.fps));
  }
  const int time_accessor =
      buffer.AddFloats(times, TINYGLTF_TYPE_SCALAR, 1, 0, true);
  // With the user's body: its rest joints, treated as the checkpoint's rest
  // pose is (camera-frame convention, flipped to y-up), for the bind pose,
  // and its mesh; the root joint still follows the motion's root.
  Skeleton yup_bind = yup_skeleton;
  BoneMesh boxes;
  BodyMesh body_mesh;
  if (context.body != nullptr) {
    const std::vector<double>& rest = context.body->rest_joints;
    if (yup_skeleton.num_joints() != kMuglNumJoints ||
        rest.size() != size_t{kMuglNumJoints} * 3 ||
        context.body->skin_joints.size() !=
            context.body->rest_vertices.size() / 3 * kMaxSkinInfluences) {
      return absl::InvalidArgumentError(
          "glTF export: the body shape does not fit the skeleton");
    }
    MUGL_ASSIGN_OR_RETURN(
        const Skeleton body_skeleton,
        MakeSkeleton(std::vector<float>(rest.begin(), rest.end()),
                     context.skeleton.parents));
    yup_bind = FlipSkeletonYUp(body_skeleton);
    body_mesh = MakeBodyMesh(*context.body);
  } else {
    boxes = MakeBoneMesh(yup_skeleton);
  }
  for (int p = 0; p < yup.num_people; ++p) {
    AddPerson(yup, yup_skeleton, yup_bind, context,
              context.body != nullptr ? nullptr : &boxes,
              context.body != nullptr ? &body_mesh : nullptr, time_accessor, p,
              &buffer, &model);
  }
  return model;
}

absl::StatusOr<std::string> Serialize(const tinygltf::Model& model,
                                      bool binary) {
  tinygltf::TinyGLTF writer;
  std::ostringstream out;
  if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/false,
                                     binary)) {
    return absl::InternalError("tinygltf could not write the glTF file");
  }
  return out.str();
}

}  // namespace

absl::StatusOr<std::string> MotionToGltf(const Motion& motion,
                                         const ExportContext& context) {
  MUGL_ASSIGN_OR_RETURN(const tinygltf::Model model,
                        BuildModel(motion, context));
  return Serialize(model, /*binary=*/false);
}

absl::StatusOr<std::string> MotionToGlb(const Motion& motion,
                                        const ExportContext& context) {
  MUGL_ASSIGN_OR_RETURN(const tinygltf::Model model,
                        BuildModel(motion, context));
  return Serialize(model, /*binary=*/true);
}

}  // namespace mugl
