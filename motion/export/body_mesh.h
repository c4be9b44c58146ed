// The user's SMPL-X body (motion/body/body_shape.h) as the glTF export skins
// it (gltf_writer.h): the shaped rest mesh in the y-up frame (F v, F =
// diag(1, -1, -1), as the skeleton's rest pose is flipped; F is a rotation,
// so the faces keep their winding), smooth vertex normals (area-weighted face
// normals, unit length; (0, 1, 0) for a vertex no face gives a direction),
// and the 24-joint skinning in sets of four.
//
// Used by the glTF writer; pure and thread-safe.
#ifndef MUGL_MOTION_EXPORT_BODY_MESH_H_
#define MUGL_MOTION_EXPORT_BODY_MESH_H_

#include <cstdint>
#include <vector>

#include "motion/body/body_shape.h"

namespace mugl {

struct BodyMesh {
  std::vector<float> positions;  // vertices x 3, y-up
  std::vector<float> normals;    // vertices x 3, unit length
  // One or two sets (JOINTS_0/WEIGHTS_0, JOINTS_1/WEIGHTS_1) of four
  // influences per vertex: sets x vertices x 4, set-major.
  int num_sets = 1;
  std::vector<uint8_t> joints;
  std::vector<float> weights;
  std::vector<uint32_t> indices;  // triangles x 3

  int num_vertices() const { return static_cast<int>(positions.size() / 3); }
};

// The mesh of `shape`: two influence sets if shape.max_influences_used > 4.
BodyMesh MakeBodyMesh(const BodyShape& shape);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_BODY_MESH_H_
