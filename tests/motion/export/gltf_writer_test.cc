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
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "motion/export/exporter.h"
#include "motion/export/file_stem.h"
#include "motion/export/json_writer.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "tests/common/shared_data.h"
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
