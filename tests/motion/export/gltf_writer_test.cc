// The glTF export: the scene's structure (nodes, skins, meshes, accessors,
// the animation, extras) and the .glb container, read back with tinygltf's
// loader; forward kinematics of the written nodes and animation reproduces
// the motion's y-up joints within 1e-5 m; the Khronos glTF-Validator finds
// no errors and no warnings; three.js's GLTFLoader with an AnimationMixer
// (tests/client/node/gltf_fk.mjs) puts every joint, at every frame, where
// the JSON export of the same motion has it, within 1e-4 m. The node checks
// skip when node or the packages are missing, the published-weights ones
// when ../shared/mugl-official is.
#include "motion/export/gltf_writer.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "motion/body/body_model.h"
#include "motion/body/body_shape.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "motion/export/exporter.h"
#include "motion/export/file_stem.h"
#include "motion/export/json_writer.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/npy.h"
#include "motion/rotation.h"
#include "tests/common/shared_data.h"
#include "tests/motion/body/synthetic_body_model.h"
#include "tests/motion/export/fk_reference.h"
#include "tests/motion/export/node_runner.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

using ::mugl::testing::Mat3;
using ::mugl::testing::MatMul;
using ::mugl::testing::MatVec;
using ::mugl::testing::QuatToMat;
using ::mugl::testing::Vec3;

constexpr double kFkTolerance = 1e-5;     // metres, our own FK
constexpr double kThreeTolerance = 1e-4;  // metres, three.js

// The motion's joints of `person` in frame t, y-up: as they are for a y-up
// motion; for a camera-frame one, (x, -y, -z) minus that of person 1's root
// in frame 0 (motion/motion.h, docs/formats.md).
std::vector<Vec3> ExpectedYUp(const Motion& m, int t, int person) {
  const int joints = kMuglNumJoints;
  std::vector<Vec3> out(joints);
  const float* base = m.joints.data();
  const float* at =
      base + ((static_cast<size_t>(t) * m.num_people + person) * joints) * 3;
  for (int j = 0; j < joints; ++j) {
    const float* p = at + j * 3;
    if (m.frame == CoordinateFrame::kYUpCentered) {
      out[j] = {p[0], p[1], p[2]};
    } else {
      out[j] = {double{p[0]} - base[0], -double{p[1]} + base[1],
                -double{p[2]} + base[2]};
    }
  }
  return out;
}

tinygltf::Model Load(const std::string& bytes, bool binary) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string error, warning;
  const bool ok =
      binary ? loader.LoadBinaryFromMemory(
                   &model, &error, &warning,
                   reinterpret_cast<const unsigned char*>(bytes.data()),
                   static_cast<unsigned int>(bytes.size()))
             : loader.LoadASCIIFromString(
                   &model, &error, &warning, bytes.data(),
                   static_cast<unsigned int>(bytes.size()), "");
  EXPECT_TRUE(ok) << error;
  EXPECT_EQ(warning, "");
  return model;
}

// The values of a float accessor (tightly packed, as the writer makes them).
std::vector<float> Floats(const tinygltf::Model& model, int index) {
  const tinygltf::Accessor& accessor = model.accessors.at(index);
  EXPECT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  const tinygltf::BufferView& view = model.bufferViews.at(accessor.bufferView);
  const int width = tinygltf::GetNumComponentsInType(accessor.type);
  std::vector<float> out(accessor.count * width);
  const unsigned char* data = model.buffers.at(view.buffer).data.data() +
                              view.byteOffset + accessor.byteOffset;
  EXPECT_LE(out.size() * sizeof(float), view.byteLength);
  std::memcpy(out.data(), data, out.size() * sizeof(float));
  return out;
}

template <typename T>
std::vector<T> Integers(const tinygltf::Model& model, int index) {
  const tinygltf::Accessor& accessor = model.accessors.at(index);
  const tinygltf::BufferView& view = model.bufferViews.at(accessor.bufferView);
  const int width = tinygltf::GetNumComponentsInType(accessor.type);
  std::vector<T> out(accessor.count * width);
  EXPECT_EQ(static_cast<size_t>(
                tinygltf::GetComponentSizeInBytes(accessor.componentType)),
            sizeof(T));
  std::memcpy(out.data(),
              model.buffers.at(view.buffer).data.data() + view.byteOffset +
                  accessor.byteOffset,
              out.size() * sizeof(T));
  return out;
}

// World positions of every node at keyframe `frame`: rest TRS, overridden by
// the animation's channels, composed down the node tree from the scene roots.
std::vector<Vec3> NodeWorldPositions(const tinygltf::Model& model, int frame) {
  const size_t n = model.nodes.size();
  std::vector<Vec3> translation(n, Vec3{0, 0, 0});
  std::vector<Mat3> rotation(n, Mat3{1, 0, 0, 0, 1, 0, 0, 0, 1});
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Node& node = model.nodes[i];
    EXPECT_TRUE(node.matrix.empty());
    EXPECT_TRUE(node.scale.empty());
    if (!node.translation.empty()) {
      translation[i] = {node.translation[0], node.translation[1],
                        node.translation[2]};
    }
    if (!node.rotation.empty()) {
      rotation[i] = QuatToMat(node.rotation[3], node.rotation[0],
                              node.rotation[1], node.rotation[2]);
    }
  }
  for (const tinygltf::AnimationChannel& channel :
       model.animations.at(0).channels) {
    const tinygltf::AnimationSampler& sampler =
        model.animations[0].samplers.at(channel.sampler);
    const std::vector<float> out = Floats(model, sampler.output);
    const int node = channel.target_node;
    if (channel.target_path == "translation") {
      translation[node] = {out[frame * 3], out[frame * 3 + 1],
                           out[frame * 3 + 2]};
    } else if (channel.target_path == "rotation") {
      const float* q = out.data() + frame * 4;
      rotation[node] = QuatToMat(q[3], q[0], q[1], q[2]);
    } else {
      ADD_FAILURE() << "unexpected channel path " << channel.target_path;
    }
  }
  std::vector<Vec3> world(n);
  std::vector<Mat3> world_rotation(n);
  auto visit = [&](auto&& self, int node, const Mat3& parent_rotation,
                   const Vec3& parent_position) -> void {
    const Vec3 moved = MatVec(parent_rotation, translation[node]);
    for (int k = 0; k < 3; ++k) world[node][k] = parent_position[k] + moved[k];
    world_rotation[node] = MatMul(parent_rotation, rotation[node]);
    for (int child : model.nodes[node].children) {
      self(self, child, world_rotation[node], world[node]);
    }
  };
  for (int root : model.scenes.at(0).nodes) {
    visit(visit, root, Mat3{1, 0, 0, 0, 1, 0, 0, 0, 1}, Vec3{0, 0, 0});
  }
  return world;
}

// Largest distance between FK of the written scene and the motion's y-up
// joints, over every person, frame and joint.
double WorstFkError(const tinygltf::Model& model, const Motion& m) {
  EXPECT_EQ(model.skins.size(), static_cast<size_t>(m.num_people));
  double worst = 0;
  for (int t = 0; t < m.num_frames; ++t) {
    const std::vector<Vec3> world = NodeWorldPositions(model, t);
    for (int p = 0; p < m.num_people; ++p) {
      const std::vector<Vec3> want = ExpectedYUp(m, t, p);
      const std::vector<int>& joints = model.skins[p].joints;
      for (int j = 0; j < kMuglNumJoints; ++j) {
        for (int k = 0; k < 3; ++k) {
          worst = std::max(worst, std::abs(world[joints[j]][k] - want[j][k]));
        }
      }
    }
  }
  return worst;
}

struct Fixture {
  ExportContext context;
  Motion two_people;  // camera frame, native rate
  Motion one_person;  // y-up, upsampled
};

const Fixture& RandomFixture() {
  static const Fixture* const fixture = [] {
    const Generator& generator = testing::RandomGenerator();
    auto* f = new Fixture;
    f->context = testing::ContextOf(generator);
    f->two_people = testing::Generate(
        generator, testing::ClassWithPeople(generator, 2), 3, 1, {})[0];
    OutputOptions options;
    options.frame = CoordinateFrame::kYUpCentered;
    options.upsample = true;
    f->one_person = testing::Generate(
        generator, testing::ClassWithPeople(generator, 1), 4, 1, options)[0];
    return f;
  }();
  return *fixture;
}

TEST(GltfWriterTest, SceneStructure) {
  const Fixture& f = RandomFixture();
  const Motion& m = f.two_people;
  ASSERT_EQ(m.num_people, 2);
  absl::StatusOr<std::string> text = MotionToGltf(m, f.context);
  ASSERT_TRUE(text.ok()) << text.status();
  const tinygltf::Model model = Load(*text, /*binary=*/false);

  EXPECT_EQ(model.asset.version, "2.0");
  ASSERT_EQ(model.scenes.size(), 1u);
  EXPECT_EQ(model.defaultScene, 0);
  const int joints = kMuglNumJoints;
  // Per person: the group node, the 24 joints, the body node.
  ASSERT_EQ(model.nodes.size(), static_cast<size_t>(2 * (joints + 2)));
  ASSERT_EQ(model.scenes[0].nodes.size(), 4u);
  ASSERT_EQ(model.skins.size(), 2u);
  ASSERT_EQ(model.meshes.size(), 2u);
  ASSERT_EQ(model.materials.size(), 2u);
  for (int p = 0; p < 2; ++p) {
    const std::string name = absl::StrCat("person_", p + 1);
    const tinygltf::Node& group = model.nodes[model.scenes[0].nodes[2 * p]];
    const tinygltf::Node& body = model.nodes[model.scenes[0].nodes[2 * p + 1]];
    EXPECT_EQ(group.name, name);
    EXPECT_TRUE(group.translation.empty() && group.rotation.empty());
    EXPECT_EQ(body.name, name + "_body");
    EXPECT_EQ(body.skin, p);
    EXPECT_EQ(body.mesh, p);
    const tinygltf::Skin& skin = model.skins[p];
    EXPECT_EQ(skin.name, name);
    ASSERT_EQ(skin.joints.size(), static_cast<size_t>(joints));
    ASSERT_EQ(group.children, std::vector<int>{skin.joints[0]});
    EXPECT_EQ(skin.skeleton, skin.joints[0]);
    // Joint nodes: named as the context says, children as the parents say.
    for (int j = 0; j < joints; ++j) {
      const tinygltf::Node& node = model.nodes[skin.joints[j]];
      EXPECT_EQ(node.name, f.context.joint_names[j]);
      for (int child : node.children) {
        const auto it =
            std::find(skin.joints.begin(), skin.joints.end(), child);
        ASSERT_NE(it, skin.joints.end());
        EXPECT_EQ(kMuglParents[it - skin.joints.begin()], j);
      }
    }
    // Inverse bind matrices undo the rest pose: the translation by minus the
    // y-up rest joint.
    const tinygltf::Accessor& ibm = model.accessors[skin.inverseBindMatrices];
    EXPECT_EQ(ibm.type, TINYGLTF_TYPE_MAT4);
    ASSERT_EQ(ibm.count, static_cast<size_t>(joints));
    const std::vector<float> matrices = Floats(model, skin.inverseBindMatrices);
    for (int j = 0; j < joints; ++j) {
      const float* rest = f.context.skeleton.rest_pose.data() + j * 3;
      const float* mat = matrices.data() + j * 16;
      EXPECT_FLOAT_EQ(mat[12], -rest[0]);
      EXPECT_FLOAT_EQ(mat[13], rest[1]);  // y-up: (x, -y, -z)
      EXPECT_FLOAT_EQ(mat[14], rest[2]);
      EXPECT_EQ(mat[0], 1.0f);
      EXPECT_EQ(mat[15], 1.0f);
    }
    const tinygltf::Mesh& mesh = model.meshes[p];
    ASSERT_EQ(mesh.primitives.size(), 1u);
    const tinygltf::Primitive& primitive = mesh.primitives[0];
    EXPECT_EQ(primitive.mode, TINYGLTF_MODE_TRIANGLES);
    EXPECT_EQ(primitive.material, p);
    for (const char* attribute :
         {"POSITION", "NORMAL", "JOINTS_0", "WEIGHTS_0"}) {
      EXPECT_EQ(primitive.attributes.count(attribute), 1u) << attribute;
    }
    EXPECT_EQ(model.materials[p].name, name);
  }
  EXPECT_NE(model.materials[0].pbrMetallicRoughness.baseColorFactor,
            model.materials[1].pbrMetallicRoughness.baseColorFactor);

  // One animation: per person the root's translation and 24 rotations, all
  // sampled at frame / fps.
  ASSERT_EQ(model.animations.size(), 1u);
  const tinygltf::Animation& animation = model.animations[0];
  EXPECT_EQ(animation.name, MotionFileStem(m, f.context));
  ASSERT_EQ(animation.channels.size(), static_cast<size_t>(2 * (joints + 1)));
  std::set<std::pair<int, std::string>> targets;
  for (const tinygltf::AnimationChannel& channel : animation.channels) {
    targets.insert({channel.target_node, channel.target_path});
    const tinygltf::AnimationSampler& sampler =
        animation.samplers[channel.sampler];
    EXPECT_EQ(sampler.interpolation, "LINEAR");
    const std::vector<float> times = Floats(model, sampler.input);
    ASSERT_EQ(times.size(), static_cast<size_t>(m.num_frames));
    for (int t = 0; t < m.num_frames; ++t) {
      EXPECT_NEAR(times[t], t / m.fps, 1e-6);
    }
    const tinygltf::Accessor& output = model.accessors[sampler.output];
    EXPECT_EQ(output.count, static_cast<size_t>(m.num_frames));
    EXPECT_EQ(output.type, channel.target_path == "rotation"
                               ? TINYGLTF_TYPE_VEC4
                               : TINYGLTF_TYPE_VEC3);
    if (channel.target_path == "rotation") {
      const std::vector<float> q = Floats(model, sampler.output);
      for (size_t i = 0; i < q.size(); i += 4) {
        EXPECT_NEAR(std::sqrt(q[i] * q[i] + q[i + 1] * q[i + 1] +
                              q[i + 2] * q[i + 2] + q[i + 3] * q[i + 3]),
                    1.0, 1e-6);
      }
    }
  }
  for (int p = 0; p < 2; ++p) {
    const std::vector<int>& skin = model.skins[p].joints;
    EXPECT_EQ(targets.count({skin[0], "translation"}), 1u);
    for (int j = 0; j < joints; ++j) {
      EXPECT_EQ(targets.count({skin[j], "rotation"}), 1u);
    }
  }

  // The metadata, in the scene's extras (read independently of tinygltf).
  const nlohmann::json doc = nlohmann::json::parse(*text);
  const nlohmann::json& extras = doc["scenes"][0]["extras"];
  EXPECT_EQ(extras["model_version"], f.context.model_version);
  EXPECT_EQ(extras["class_id"], m.class_id);
  EXPECT_EQ(extras["class_name"], ClassNameOf(m.class_id, f.context));
  EXPECT_EQ(extras["seed"], absl::StrCat(m.seed));
  EXPECT_EQ(extras["index"], m.index);
  EXPECT_EQ(extras["viewpoint"], m.viewpoint);
  EXPECT_EQ(extras["upsampled"], false);
  EXPECT_FLOAT_EQ(extras["fps"].get<float>(), m.fps);
  EXPECT_EQ(extras["num_people"], 2);
  EXPECT_EQ(extras["num_frames"], m.num_frames);
  EXPECT_EQ(extras["frame"], "y_up_centered");
  EXPECT_EQ(extras["units"], "metres");
  // The .gltf's one buffer is embedded.
  ASSERT_EQ(doc["buffers"].size(), 1u);
  EXPECT_EQ(doc["buffers"][0]["uri"].get<std::string>().rfind(
                "data:application/octet-stream;base64,", 0),
            0u);
}

TEST(GltfWriterTest, UpsampledMotionSaysSo) {
  const Fixture& f = RandomFixture();
  absl::StatusOr<std::string> text = MotionToGltf(f.one_person, f.context);
  ASSERT_TRUE(text.ok()) << text.status();
  const nlohmann::json doc = nlohmann::json::parse(*text);
  EXPECT_EQ(doc["scenes"][0]["extras"]["upsampled"], true);
  EXPECT_EQ(doc["scenes"][0]["extras"]["num_people"], 1);
  EXPECT_FLOAT_EQ(doc["scenes"][0]["extras"]["fps"].get<float>(),
                  f.one_person.fps);
  EXPECT_EQ(doc["nodes"].size(), static_cast<size_t>(kMuglNumJoints + 2));
  EXPECT_EQ(doc["skins"].size(), 1u);
}

TEST(GltfWriterTest, BodyMeshIsSkinnedToTheSkeleton) {
  const Fixture& f = RandomFixture();
  absl::StatusOr<std::string> text = MotionToGltf(f.one_person, f.context);
  ASSERT_TRUE(text.ok()) << text.status();
  const tinygltf::Model model = Load(*text, /*binary=*/false);
  const tinygltf::Primitive& primitive = model.meshes.at(0).primitives.at(0);
  const int positions_index = primitive.attributes.at("POSITION");
  const std::vector<float> positions = Floats(model, positions_index);
  const std::vector<float> normals =
      Floats(model, primitive.attributes.at("NORMAL"));
  const std::vector<uint8_t> joints =
      Integers<uint8_t>(model, primitive.attributes.at("JOINTS_0"));
  const std::vector<float> weights =
      Floats(model, primitive.attributes.at("WEIGHTS_0"));
  const std::vector<uint16_t> indices =
      Integers<uint16_t>(model, primitive.indices);
  const size_t vertices = positions.size() / 3;
  ASSERT_GT(vertices, 0u);
  ASSERT_EQ(normals.size(), vertices * 3);
  ASSERT_EQ(joints.size(), vertices * 4);
  ASSERT_EQ(weights.size(), vertices * 4);
  ASSERT_EQ(indices.size() % 3, 0u);
  std::set<int> skinned;
  for (size_t v = 0; v < vertices; ++v) {
    ASSERT_LT(joints[v * 4], kMuglNumJoints);
    skinned.insert(joints[v * 4]);
    EXPECT_EQ(weights[v * 4], 1.0f);
    EXPECT_NEAR(
        std::hypot(normals[v * 3], normals[v * 3 + 1], normals[v * 3 + 2]), 1.0,
        1e-6);
  }
  for (uint16_t index : indices) EXPECT_LT(index, vertices);
  // Every joint carries a box (its bones or its leaf stub).
  EXPECT_EQ(skinned.size(), static_cast<size_t>(kMuglNumJoints));
  // POSITION's bounds are the data's, and hold every rest joint.
  const tinygltf::Accessor& accessor = model.accessors[positions_index];
  ASSERT_EQ(accessor.minValues.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    float lo = positions[k], hi = positions[k];
    for (size_t v = 0; v < vertices; ++v) {
      lo = std::min(lo, positions[v * 3 + k]);
      hi = std::max(hi, positions[v * 3 + k]);
    }
    EXPECT_EQ(accessor.minValues[k], lo);
    EXPECT_EQ(accessor.maxValues[k], hi);
    for (int j = 0; j < kMuglNumJoints; ++j) {
      const float rest =
          (k == 0 ? 1 : -1) * f.context.skeleton.rest_pose[j * 3 + k];
      EXPECT_GE(rest, lo);
      EXPECT_LE(rest, hi);
    }
  }
}

uint32_t ReadU32(const std::string& bytes, size_t at) {
  uint32_t value;
  std::memcpy(&value, bytes.data() + at, 4);
  return value;
}

TEST(GltfWriterTest, GlbContainer) {
  const Fixture& f = RandomFixture();
  absl::StatusOr<std::string> glb = MotionToGlb(f.two_people, f.context);
  ASSERT_TRUE(glb.ok()) << glb.status();
  ASSERT_GE(glb->size(), 28u);
  EXPECT_EQ(glb->substr(0, 4), "glTF");
  EXPECT_EQ(ReadU32(*glb, 4), 2u);
  EXPECT_EQ(ReadU32(*glb, 8), glb->size());
  const uint32_t json_length = ReadU32(*glb, 12);
  EXPECT_EQ(ReadU32(*glb, 16), 0x4E4F534Au);  // "JSON"
  EXPECT_EQ(json_length % 4, 0u);
  const size_t bin_at = 20 + json_length;
  ASSERT_LE(bin_at + 8, glb->size());
  const uint32_t bin_length = ReadU32(*glb, bin_at);
  EXPECT_EQ(ReadU32(*glb, bin_at + 4), 0x004E4942u);  // "BIN\0"
  EXPECT_EQ(bin_length % 4, 0u);
  EXPECT_EQ(bin_at + 8 + bin_length, glb->size());
  const nlohmann::json doc =
      nlohmann::json::parse(glb->substr(20, json_length));
  ASSERT_EQ(doc["buffers"].size(), 1u);
  EXPECT_FALSE(doc["buffers"][0].contains("uri"));
  EXPECT_LE(doc["buffers"][0]["byteLength"].get<size_t>(), bin_length);
  // The same scene as the .gltf.
  const nlohmann::json text =
      nlohmann::json::parse(*MotionToGltf(f.two_people, f.context));
  for (const char* key : {"nodes", "skins", "meshes", "materials", "animations",
                          "accessors", "bufferViews", "scenes"}) {
    EXPECT_EQ(doc[key], text[key]) << key;
  }
}

TEST(GltfWriterTest, ForwardKinematicsReproducesTheJoints) {
  const Fixture& f = RandomFixture();
  for (const Motion* m : {&f.two_people, &f.one_person}) {
    for (bool binary : {false, true}) {
      absl::StatusOr<std::string> bytes =
          binary ? MotionToGlb(*m, f.context) : MotionToGltf(*m, f.context);
      ASSERT_TRUE(bytes.ok()) << bytes.status();
      const tinygltf::Model model = Load(*bytes, binary);
      EXPECT_LT(WorstFkError(model, *m), kFkTolerance)
          << m->num_people << " people, binary " << binary;
    }
  }
}

TEST(GltfWriterTest, NeedsRotationsAndFrames) {
  const Fixture& f = RandomFixture();
  Motion m = f.two_people;
  m.rotations.clear();
  EXPECT_EQ(MotionToGltf(m, f.context).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(MotionToGlb(m, f.context).status().code(),
            absl::StatusCode::kFailedPrecondition);
  for (ExportFormat format : {ExportFormat::kGltf, ExportFormat::kGlb}) {
    EXPECT_EQ(RenderExportFiles({&m, 1}, format, f.context).status().code(),
              absl::StatusCode::kFailedPrecondition);
  }
  Motion empty = f.two_people;
  empty.num_frames = 0;
  empty.joints.clear();
  empty.trajectory.clear();
  empty.rotations.clear();
  EXPECT_FALSE(MotionToGltf(empty, f.context).ok());
}

TEST(GltfWriterTest, ExportFilesNamesAndMediaTypes) {
  const Fixture& f = RandomFixture();
  const std::vector<Motion> motions = {f.two_people, f.one_person};
  for (ExportFormat format : {ExportFormat::kGltf, ExportFormat::kGlb}) {
    absl::StatusOr<std::vector<ExportFile>> files =
        RenderExportFiles(motions, format, f.context);
    ASSERT_TRUE(files.ok()) << files.status();
    ASSERT_EQ(files->size(), 2u);
    const bool binary = format == ExportFormat::kGlb;
    for (size_t i = 0; i < 2; ++i) {
      EXPECT_EQ((*files)[i].name, MotionFileStem(motions[i], f.context) +
                                      (binary ? ".glb" : ".gltf"));
      EXPECT_EQ((*files)[i].media_type,
                binary ? "model/gltf-binary" : "model/gltf+json");
      EXPECT_EQ((*files)[i].bytes,
                *(binary ? MotionToGlb(motions[i], f.context)
                         : MotionToGltf(motions[i], f.context)));
    }
  }
}

// --- with the user's SMPL-X body (a synthetic model) ----------------------

// `context` with a synthetic body fitted to its skeleton; `max8` makes some
// vertices weigh on more than four joints (JOINTS_1/WEIGHTS_1).
struct BodyFixture {
  SmplxBodyModel model;
  ExportContext context;
};

BodyFixture WithBody(const ExportContext& context, bool max8,
                     int num_vertices = 300) {
  BodyFixture f;
  testing::SyntheticModelOptions options;
  options.num_vertices = num_vertices;
  options.num_faces = 2 * num_vertices;
  std::vector<std::pair<std::string, std::string>> arrays =
      testing::SyntheticSmplxArrays(31, options);
  if (max8) {
    for (auto& [name, npy] : arrays) {
      if (name != "weights") continue;
      std::vector<double> w = *NpyAsDoubles(*ParseNpy(npy));
      for (int v = 0; v < num_vertices; v += 7) {  // 7 body joints + a finger
        std::fill(w.begin() + v * 55, w.begin() + v * 55 + 55, 0.0);
        for (int j : {0, 3, 6, 9, 12, 15, 20, 30}) w[v * 55 + j] = 0.125;
      }
      npy = SerializeNpy("<f8", {num_vertices, 55}, w.data(), w.size() * 8);
    }
  }
  absl::StatusOr<SmplxBodyModel> model = ParseSmplxBodyModel(
      testing::SyntheticNpz(arrays, false), "/models/SMPLX_NEUTRAL.npz");
  EXPECT_TRUE(model.ok()) << model.status();
  f.model = *model;
  absl::StatusOr<BodyShape> shape = FitBodyShape(f.model, context.skeleton, 10);
  EXPECT_TRUE(shape.ok()) << shape.status();
  f.context = context;
  f.context.body = std::make_shared<const BodyShape>(*std::move(shape));
  return f;
}

using Mat4 = std::array<double, 16>;  // column-major, as glTF

Mat4 Mat4Mul(const Mat4& a, const Mat4& b) {
  Mat4 out{};
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 4; ++k) out[c * 4 + r] += a[k * 4 + r] * b[c * 4 + k];
    }
  }
  return out;
}

// Every node's world matrix at keyframe `frame`, from the file alone.
std::vector<Mat4> NodeWorldMatrices(const tinygltf::Model& model, int frame) {
  const size_t n = model.nodes.size();
  std::vector<Vec3> translation(n, Vec3{0, 0, 0});
  std::vector<std::array<double, 4>> rotation(n, {0, 0, 0, 1});  // x y z w
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Node& node = model.nodes[i];
    if (!node.translation.empty()) {
      translation[i] = {node.translation[0], node.translation[1],
                        node.translation[2]};
    }
    if (!node.rotation.empty()) {
      rotation[i] = {node.rotation[0], node.rotation[1], node.rotation[2],
                     node.rotation[3]};
    }
  }
  for (const tinygltf::AnimationChannel& channel :
       model.animations.at(0).channels) {
    const std::vector<float> out =
        Floats(model, model.animations[0].samplers.at(channel.sampler).output);
    const int node = channel.target_node;
    if (channel.target_path == "translation") {
      translation[node] = {out[frame * 3], out[frame * 3 + 1],
                           out[frame * 3 + 2]};
    } else {
      rotation[node] = {out[frame * 4], out[frame * 4 + 1], out[frame * 4 + 2],
                        out[frame * 4 + 3]};
    }
  }
  std::vector<Mat4> world(n);
  auto local = [&](size_t i) {
    const auto& q = rotation[i];
    const Mat3 r = QuatToMat(q[3], q[0], q[1], q[2]);
    Mat4 m{};
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) m[col * 4 + row] = r[row * 3 + col];
      m[12 + row] = translation[i][row];
    }
    m[15] = 1;
    return m;
  };
  auto visit = [&](auto&& self, int node, const Mat4& parent) -> void {
    world[node] = Mat4Mul(parent, local(node));
    for (int child : model.nodes[node].children) self(self, child, world[node]);
  };
  const Mat4 identity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  for (int root : model.scenes.at(0).nodes) visit(visit, root, identity);
  return world;
}

// Person `p`'s skinned vertices at keyframe `frame` as a glTF viewer computes
// them: sum over JOINTS_n/WEIGHTS_n of w * world(joint) * inverseBind * v.
std::vector<double> FileSkinnedVertices(const tinygltf::Model& model, int p,
                                        int frame) {
  const std::vector<Mat4> world = NodeWorldMatrices(model, frame);
  const tinygltf::Node& mesh_node =
      model.nodes.at(model.scenes[0].nodes.at(2 * p + 1));
  const tinygltf::Skin& skin = model.skins.at(mesh_node.skin);
  const std::vector<float> ibm = Floats(model, skin.inverseBindMatrices);
  std::vector<Mat4> joint_matrix(skin.joints.size());
  for (size_t j = 0; j < skin.joints.size(); ++j) {
    Mat4 inverse;
    std::copy(ibm.begin() + j * 16, ibm.begin() + j * 16 + 16, inverse.begin());
    joint_matrix[j] = Mat4Mul(world[skin.joints[j]], inverse);
  }
  const tinygltf::Primitive& primitive =
      model.meshes.at(mesh_node.mesh).primitives.at(0);
  const std::vector<float> positions =
      Floats(model, primitive.attributes.at("POSITION"));
  const size_t nv = positions.size() / 3;
  std::vector<double> out(nv * 3, 0.0);
  for (int set = 0; set < 2; ++set) {
    const auto j_it = primitive.attributes.find(absl::StrCat("JOINTS_", set));
    if (j_it == primitive.attributes.end()) break;
    const std::vector<uint8_t> joints = Integers<uint8_t>(model, j_it->second);
    const std::vector<float> weights =
        Floats(model, primitive.attributes.at(absl::StrCat("WEIGHTS_", set)));
    for (size_t v = 0; v < nv; ++v) {
      for (int i = 0; i < 4; ++i) {
        const double w = weights[v * 4 + i];
        const Mat4& m = joint_matrix.at(joints[v * 4 + i]);
        for (int r = 0; r < 3; ++r) {
          out[v * 3 + r] +=
              w * (m[r] * positions[v * 3] + m[4 + r] * positions[v * 3 + 1] +
                   m[8 + r] * positions[v * 3 + 2] + m[12 + r]);
        }
      }
    }
  }
  return out;
}

// The motion's local rotations of person p at frame t as row-major matrices
// in the camera frame (a y-up motion's are conjugated back by F).
std::vector<float> CameraRotmats(const Motion& m, int t, int p) {
  std::vector<float> r(kMuglNumJoints * 9);
  for (int j = 0; j < kMuglNumJoints; ++j) {
    const float* q =
        m.rotations.data() +
        ((static_cast<size_t>(t) * m.num_people + p) * kMuglNumJoints + j) * 4;
    QuaternionToRotmat(q, r.data() + j * 9);
    if (m.frame == CoordinateFrame::kYUpCentered) {
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
          if ((a == 0) != (b == 0)) r[j * 9 + a * 3 + b] *= -1;
        }
      }
    }
  }
  return r;
}

// The motion's root joint of person p at frame t in the camera frame (for a
// y-up motion, F times its y-up root: the same up to the centring, which
// the caller's F undoes).
Vec3 CameraRoot(const Motion& m, const ExportContext& context, int t, int p) {
  const float* tr =
      m.trajectory.data() + (static_cast<size_t>(t) * m.num_people + p) * 3;
  Vec3 root;
  for (int k = 0; k < 3; ++k) {
    const float rest = context.skeleton.rest_pose[k];
    root[k] = m.frame == CoordinateFrame::kYUpCentered
                  ? (k == 0 ? 1 : -1) * ((k == 0 ? 1 : -1) * rest + tr[k])
                  : rest + tr[k];
  }
  return root;
}

// A plain 55-joint LBS of the model's shaped mesh (the hands and right eye
// unrotated), independent of SkinBodyShape: camera-frame vertices.
std::vector<double> Skin55(const SmplxBodyModel& model, const BodyShape& shape,
                           const std::vector<float>& rotmats,
                           const Vec3& root) {
  const int nv = model.num_vertices;
  std::vector<double> j(55 * 3, 0.0);
  for (int r = 0; r < 55; ++r) {
    for (int v = 0; v < nv; ++v) {
      for (int k = 0; k < 3; ++k) {
        j[r * 3 + k] +=
            model.j_regressor[r * nv + v] * shape.rest_vertices[v * 3 + k];
      }
    }
  }
  std::vector<Mat3> g(55);
  std::vector<Vec3> at(55);
  for (int a = 0; a < 55; ++a) {
    Mat3 r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    if (a < 24)
      std::copy(rotmats.begin() + a * 9, rotmats.begin() + a * 9 + 9,
                r.begin());
    const int parent = model.parents[a];
    Vec3 offset;
    for (int k = 0; k < 3; ++k) {
      offset[k] = j[a * 3 + k] - (parent < 0 ? 0 : j[parent * 3 + k]);
    }
    if (parent < 0) {
      g[a] = r;
      at[a] = offset;
    } else {
      g[a] = MatMul(g[parent], r);
      const Vec3 moved = MatVec(g[parent], offset);
      for (int k = 0; k < 3; ++k) at[a][k] = at[parent][k] + moved[k];
    }
  }
  // smplx's transl puts the root joint at `root`.
  Vec3 transl;
  for (int k = 0; k < 3; ++k) transl[k] = root[k] - j[k];
  std::vector<double> out(nv * 3, 0.0);
  for (int v = 0; v < nv; ++v) {
    for (int a = 0; a < 55; ++a) {
      const double w = model.weights[v * 55 + a];
      if (w == 0) continue;
      const Vec3 d = {shape.rest_vertices[v * 3] - j[a * 3],
                      shape.rest_vertices[v * 3 + 1] - j[a * 3 + 1],
                      shape.rest_vertices[v * 3 + 2] - j[a * 3 + 2]};
      const Vec3 moved = MatVec(g[a], d);
      for (int k = 0; k < 3; ++k) out[v * 3 + k] += w * (moved[k] + at[a][k]);
    }
    for (int k = 0; k < 3; ++k) out[v * 3 + k] += transl[k];
  }
  return out;
}

TEST(GltfBodyTest, FileSkinningIsTheBodysSkinning) {
  const Fixture& f = RandomFixture();
  for (bool max8 : {false, true}) {
    const BodyFixture b = WithBody(f.context, max8);
    const BodyShape& shape = *b.context.body;
    ASSERT_EQ(shape.max_influences_used > 4, max8);
    for (const Motion* m : {&f.two_people, &f.one_person}) {
      for (bool binary : {false, true}) {
        SCOPED_TRACE(absl::StrCat("max8 ", max8, ", people ", m->num_people,
                                  ", binary ", binary));
        absl::StatusOr<std::string> bytes =
            binary ? MotionToGlb(*m, b.context) : MotionToGltf(*m, b.context);
        ASSERT_TRUE(bytes.ok()) << bytes.status();
        const tinygltf::Model model = Load(*bytes, binary);
        ASSERT_EQ(model.skins.size(), static_cast<size_t>(m->num_people));
        const tinygltf::Primitive& primitive =
            model.meshes.at(0).primitives.at(0);
        EXPECT_EQ(primitive.attributes.count("JOINTS_1"), max8 ? 1u : 0u);
        EXPECT_EQ(model.accessors.at(primitive.indices).count,
                  shape.faces.size());
        // The centring of a camera-frame motion: person 1's root, frame 0.
        Vec3 centre = {0, 0, 0};
        if (m->frame == CoordinateFrame::kCamera) {
          centre = {m->joints[0], m->joints[1], m->joints[2]};
        }
        double worst = 0, worst55 = 0;
        for (int t = 0; t < m->num_frames; ++t) {
          for (int p = 0; p < m->num_people; ++p) {
            const std::vector<double> file = FileSkinnedVertices(model, p, t);
            const std::vector<float> rotmats = CameraRotmats(*m, t, p);
            const Vec3 root = CameraRoot(*m, f.context, t, p);
            const float translation[3] = {
                static_cast<float>(root[0] - shape.rest_joints[0]),
                static_cast<float>(root[1] - shape.rest_joints[1]),
                static_cast<float>(root[2] - shape.rest_joints[2])};
            std::vector<float> cam;
            SkinBodyShape(shape, rotmats.data(), translation, &cam);
            const std::vector<double> cam55 =
                Skin55(b.model, shape, rotmats, root);
            ASSERT_EQ(file.size(), cam.size());
            for (size_t i = 0; i < file.size(); ++i) {
              // y-up: F (v - centre).
              const double sign = i % 3 == 0 ? 1 : -1;
              worst = std::max(
                  worst, std::abs(file[i] - sign * (cam[i] - centre[i % 3])));
              worst55 = std::max(
                  worst55,
                  std::abs(file[i] - sign * (cam55[i] - centre[i % 3])));
            }
          }
        }
        EXPECT_LT(worst, kFkTolerance);
        // Beyond 8 influences nothing is dropped here, so the 55-joint
        // skinning agrees too.
        EXPECT_LT(worst55, kFkTolerance);
      }
    }
  }
}

TEST(GltfBodyTest, BindPoseIsTheBodysRestJointsAndExtrasNameIt) {
  const Fixture& f = RandomFixture();
  const BodyFixture b = WithBody(f.context, false);
  const BodyShape& shape = *b.context.body;
  absl::StatusOr<std::string> text = MotionToGltf(f.two_people, b.context);
  ASSERT_TRUE(text.ok()) << text.status();
  const tinygltf::Model model = Load(*text, false);
  for (int p = 0; p < 2; ++p) {
    const tinygltf::Skin& skin = model.skins.at(p);
    const std::vector<float> ibm = Floats(model, skin.inverseBindMatrices);
    for (int j = 0; j < kMuglNumJoints; ++j) {
      for (int k = 0; k < 3; ++k) {
        const double sign = k == 0 ? 1 : -1;
        EXPECT_NEAR(ibm[j * 16 + 12 + k], -sign * shape.rest_joints[j * 3 + k],
                    1e-6);
        const int parent = kMuglParents[j];
        const double offset =
            shape.rest_joints[j * 3 + k] -
            (parent < 0 ? 0 : shape.rest_joints[parent * 3 + k]);
        EXPECT_NEAR(model.nodes[skin.joints[j]].translation[k], sign * offset,
                    1e-6);
      }
    }
    // The mesh: the shaped rest vertices, flipped; the same node names.
    const tinygltf::Node& mesh_node =
        model.nodes.at(model.scenes[0].nodes[2 * p + 1]);
    EXPECT_EQ(mesh_node.name, absl::StrCat("person_", p + 1, "_body"));
    const std::vector<float> positions = Floats(
        model,
        model.meshes[mesh_node.mesh].primitives[0].attributes.at("POSITION"));
    ASSERT_EQ(positions.size(), shape.rest_vertices.size());
    for (size_t i = 0; i < positions.size(); ++i) {
      EXPECT_EQ(positions[i], (i % 3 == 0 ? 1 : -1) * shape.rest_vertices[i]);
    }
    const std::vector<float> normals = Floats(
        model,
        model.meshes[mesh_node.mesh].primitives[0].attributes.at("NORMAL"));
    for (size_t v = 0; v < normals.size() / 3; ++v) {
      EXPECT_NEAR(
          std::hypot(normals[v * 3], normals[v * 3 + 1], normals[v * 3 + 2]),
          1.0, 1e-6);
    }
  }
  const tinygltf::Value& extras = model.scenes[0].extras;
  EXPECT_EQ(extras.Get("body_model").Get<std::string>(), "SMPLX_NEUTRAL.npz");
  EXPECT_EQ(extras.Get("num_betas").GetNumberAsInt(), 10);
  EXPECT_NEAR(extras.Get("fit_rms_m").GetNumberAsDouble(), shape.fit_rms_m,
              1e-12);
  EXPECT_NEAR(extras.Get("fit_max_m").GetNumberAsDouble(), shape.fit_max_m,
              1e-12);
  // Everything else as without a body.
  const tinygltf::Model plain =
      Load(*MotionToGltf(f.two_people, f.context), false);
  EXPECT_EQ(plain.nodes.size(), model.nodes.size());
  for (size_t i = 0; i < plain.nodes.size(); ++i) {
    EXPECT_EQ(plain.nodes[i].name, model.nodes[i].name);
  }
  EXPECT_EQ(plain.animations[0].channels.size(),
            model.animations[0].channels.size());
  EXPECT_FALSE(plain.scenes[0].extras.Has("body_model"));
  // The root joint still follows the motion's root: its translation track is
  // the same as without a body.
  const auto root_track = [](const tinygltf::Model& m) {
    return Floats(m, m.animations[0]
                         .samplers.at(m.animations[0].channels[0].sampler)
                         .output);
  };
  EXPECT_EQ(root_track(plain), root_track(model));
}

// --- the Khronos glTF-Validator and three.js under node ---------------------

int ClassNamed(const Generator& generator, const std::string& name) {
  const std::vector<std::string>& names = generator.manifest().class_names;
  auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

// Writes `motions` as .gltf and as .glb into a new folder; the paths.
std::vector<std::string> WriteBoth(const std::vector<Motion>& motions,
                                   const ExportContext& context) {
  const std::string dir = testing::MakeTempDir();
  std::vector<std::string> paths;
  for (ExportFormat format : {ExportFormat::kGltf, ExportFormat::kGlb}) {
    absl::StatusOr<std::vector<std::string>> written =
        ExportMotions(motions, format, dir, context);
    EXPECT_TRUE(written.ok()) << written.status();
    if (written.ok()) {
      paths.insert(paths.end(), written->begin(), written->end());
    }
  }
  return paths;
}

void ExpectValid(const std::vector<Motion>& motions,
                 const ExportContext& context) {
  const std::vector<std::string> paths = WriteBoth(motions, context);
  ASSERT_EQ(paths.size(), 2 * motions.size());
  const nlohmann::json reports =
      testing::RunNodeScript("gltf_validate.mjs", paths);
  ASSERT_TRUE(reports.is_array());
  ASSERT_EQ(reports.size(), paths.size());
  for (const nlohmann::json& report : reports) {
    EXPECT_EQ(report["numErrors"], 0) << report.dump(1);
    EXPECT_EQ(report["numWarnings"], 0) << report.dump(1);
    // Infos and hints are allowed but listed (e.g. unused objects).
    for (const nlohmann::json& message : report["messages"]) {
      std::printf("%s: %s %s\n", report["file"].get<std::string>().c_str(),
                  message["code"].get<std::string>().c_str(),
                  message["message"].get<std::string>().c_str());
    }
  }
}

// three.js's joints of every person and frame against the JSON export of the
// same motion (a y-up motion: the glTF is in the y-up frame).
void ExpectThreeMatchesJson(const std::vector<Motion>& motions,
                            const ExportContext& context) {
  const std::vector<std::string> paths = WriteBoth(motions, context);
  ASSERT_EQ(paths.size(), 2 * motions.size());
  for (size_t i = 0; i < paths.size(); ++i) {
    const Motion& m = motions[i % motions.size()];
    ASSERT_EQ(m.frame, CoordinateFrame::kYUpCentered);
    absl::StatusOr<std::string> json_text = MotionJsonText(m, context);
    ASSERT_TRUE(json_text.ok()) << json_text.status();
    const nlohmann::json json = nlohmann::json::parse(*json_text);
    const nlohmann::json read =
        testing::RunNodeScript("gltf_fk.mjs", {paths[i]});
    ASSERT_TRUE(read.is_object());
    EXPECT_EQ(read["extras"]["class_name"], json["class_name"]);
    EXPECT_EQ(read["extras"]["seed"], absl::StrCat(m.seed));
    ASSERT_EQ(read["times"].size(), static_cast<size_t>(m.num_frames));
    for (int t = 0; t < m.num_frames; ++t) {
      EXPECT_NEAR(read["times"][t].get<double>(), t / json["fps"].get<double>(),
                  1e-6);
    }
    ASSERT_EQ(read["people"].size(), static_cast<size_t>(m.num_people));
    double worst = 0;
    for (int p = 0; p < m.num_people; ++p) {
      const nlohmann::json& person = read["people"][p];
      EXPECT_EQ(person["name"], absl::StrCat("person_", p + 1, "_body"));
      // The file names both people's joints as the JSON does; three.js
      // makes repeated node names unique by appending "_1", "_2", ...
      ASSERT_EQ(person["joints"].size(), json["joint_names"].size());
      for (size_t j = 0; j < json["joint_names"].size(); ++j) {
        const std::string want = json["joint_names"][j];
        EXPECT_EQ(person["joints"][j],
                  p == 0 ? want : absl::StrCat(want, "_", p));
      }
      ASSERT_EQ(person["frames"].size(), static_cast<size_t>(m.num_frames));
      for (int t = 0; t < m.num_frames; ++t) {
        for (int j = 0; j < kMuglNumJoints; ++j) {
          for (int k = 0; k < 3; ++k) {
            worst = std::max(
                worst, std::abs(person["frames"][t][j][k].get<double>() -
                                json["joints"][t][p][j][k].get<double>()));
          }
        }
      }
    }
    EXPECT_LT(worst, kThreeTolerance) << paths[i];
  }
}

// One- and two-person, native and upsampled motions of a generator, y-up.
std::vector<Motion> ValidatorMotions(const Generator& generator, int one,
                                     int two) {
  OutputOptions native, upsampled;
  native.frame = upsampled.frame = CoordinateFrame::kYUpCentered;
  upsampled.upsample = true;
  return {testing::Generate(generator, one, 7, 1, native, 0)[0],
          testing::Generate(generator, one, 7, 1, upsampled, 1)[0],
          testing::Generate(generator, two, 7, 1, native, 2)[0],
          testing::Generate(generator, two, 7, 1, upsampled, 3)[0]};
}

#define MUGL_SKIP_WITHOUT_NODE_PACKAGE(package)                          \
  if (!testing::HaveNodePackage(package)) {                              \
    GTEST_SKIP() << "needs node and " << package << ": npm ci --prefix " \
                 << testing::NodeScriptsDir();                           \
  }

TEST(GltfValidatorTest, RandomCheckpoint) {
  MUGL_SKIP_WITHOUT_NODE_PACKAGE("gltf-validator");
  const Generator& generator = testing::RandomGenerator();
  std::vector<Motion> motions =
      ValidatorMotions(generator, testing::ClassWithPeople(generator, 1),
                       testing::ClassWithPeople(generator, 2));
  motions.push_back(RandomFixture().two_people);  // camera frame
  ExpectValid(motions, testing::ContextOf(generator));
}

TEST(GltfValidatorTest, WithABody) {
  MUGL_SKIP_WITHOUT_NODE_PACKAGE("gltf-validator");
  const Generator& generator = testing::RandomGenerator();
  const std::vector<Motion> motions =
      ValidatorMotions(generator, testing::ClassWithPeople(generator, 1),
                       testing::ClassWithPeople(generator, 2));
  for (bool max8 : {false, true}) {
    ExpectValid(motions, WithBody(testing::ContextOf(generator), max8).context);
  }
}

TEST(GltfValidatorTest, PublishedWeights) {
  MUGL_SKIP_WITHOUT_SHARED(testing::kPublishedWeightsFile);
  MUGL_SKIP_WITHOUT_NODE_PACKAGE("gltf-validator");
  const Generator& generator = *testing::PublishedGenerator();
  const int drink = ClassNamed(generator, "drink water");
  const int hugging = ClassNamed(generator, "hugging");
  ASSERT_GE(drink, 0);
  ASSERT_GE(hugging, 0);
  ExpectValid(ValidatorMotions(generator, drink, hugging),
              testing::ContextOf(generator));
}

TEST(GltfThreeJsTest, RandomCheckpoint) {
  MUGL_SKIP_WITHOUT_NODE_PACKAGE("three");
  const Generator& generator = testing::RandomGenerator();
  ExpectThreeMatchesJson(
      ValidatorMotions(generator, testing::ClassWithPeople(generator, 1),
                       testing::ClassWithPeople(generator, 2)),
      testing::ContextOf(generator));
}

TEST(GltfThreeJsTest, PublishedWeights) {
  MUGL_SKIP_WITHOUT_SHARED(testing::kPublishedWeightsFile);
  MUGL_SKIP_WITHOUT_NODE_PACKAGE("three");
  const Generator& generator = *testing::PublishedGenerator();
  const int drink = ClassNamed(generator, "drink water");
  const int hugging = ClassNamed(generator, "hugging");
  ASSERT_GE(drink, 0);
  ASSERT_GE(hugging, 0);
  ExpectThreeMatchesJson(ValidatorMotions(generator, drink, hugging),
                         testing::ContextOf(generator));
}

}  // namespace
}  // namespace mugl
