// A simple visible body for a skeleton's rest pose, for the glTF export
// (gltf_writer.h): one tapered box per bone, from the parent joint (wide end)
// to the child joint, rigidly skinned to the parent, and one short box per
// leaf joint continuing its bone by half its length (or 5 cm straight up),
// skinned to the leaf itself. Flat-shaded: four vertices and one normal per
// face, faces wound counter-clockwise seen from outside (glTF's front face).
//
// Used by the glTF writer; pure and thread-safe.
#ifndef MUGL_MOTION_EXPORT_BONE_MESH_H_
#define MUGL_MOTION_EXPORT_BONE_MESH_H_

#include <cstdint>
#include <vector>

#include "motion/kinematics.h"

namespace mugl {

// The mesh, in the skeleton's own frame and units (rest pose positions).
struct BoneMesh {
  std::vector<float> positions;   // vertices x 3
  std::vector<float> normals;     // vertices x 3, unit length
  std::vector<uint8_t> joints;    // vertices x 4: the skinning joint, 0, 0, 0
  std::vector<float> weights;     // vertices x 4: 1, 0, 0, 0
  std::vector<uint16_t> indices;  // triangles x 3

  int num_vertices() const { return static_cast<int>(positions.size() / 3); }
};

// The boxes of `skeleton` (at most kMaxJoints joints, so the joint indices
// fit a byte and the vertex count 16 bits). Bones shorter than 1 mm get no box.
BoneMesh MakeBoneMesh(const Skeleton& skeleton);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_BONE_MESH_H_
