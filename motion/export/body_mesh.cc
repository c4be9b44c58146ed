#include "motion/export/body_mesh.h"

#include <cmath>
#include <cstddef>

namespace mugl {

BodyMesh MakeBodyMesh(const BodyShape& shape) {
  BodyMesh mesh;
  const size_t nv = shape.rest_vertices.size() / 3;
  mesh.positions.resize(nv * 3);
  for (size_t v = 0; v < nv; ++v) {
    mesh.positions[v * 3] = shape.rest_vertices[v * 3];
    mesh.positions[v * 3 + 1] = -shape.rest_vertices[v * 3 + 1];
    mesh.positions[v * 3 + 2] = -shape.rest_vertices[v * 3 + 2];
  }
  mesh.indices.assign(shape.faces.begin(), shape.faces.end());

  // Area-weighted normals: the sum of the (unnormalised) face normals.
  std::vector<double> sum(nv * 3, 0.0);
  for (size_t f = 0; f + 2 < mesh.indices.size(); f += 3) {
    const float* a = mesh.positions.data() + size_t{mesh.indices[f]} * 3;
    const float* b = mesh.positions.data() + size_t{mesh.indices[f + 1]} * 3;
    const float* c = mesh.positions.data() + size_t{mesh.indices[f + 2]} * 3;
    const double u[3] = {double{b[0]} - a[0], double{b[1]} - a[1],
                         double{b[2]} - a[2]};
    const double w[3] = {double{c[0]} - a[0], double{c[1]} - a[1],
                         double{c[2]} - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                         u[0] * w[1] - u[1] * w[0]};
    for (int corner = 0; corner < 3; ++corner) {
      double* s = sum.data() + size_t{mesh.indices[f + corner]} * 3;
      for (int k = 0; k < 3; ++k) s[k] += n[k];
    }
  }
  mesh.normals.resize(nv * 3);
  for (size_t v = 0; v < nv; ++v) {
    const double* s = sum.data() + v * 3;
    const double length = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (int k = 0; k < 3; ++k) {
      mesh.normals[v * 3 + k] = length > 1e-20
                                    ? static_cast<float>(s[k] / length)
                                : k == 1 ? 1
                                         : 0;
    }
  }

  mesh.num_sets = shape.max_influences_used > 4 ? 2 : 1;
  mesh.joints.resize(mesh.num_sets * nv * 4);
  mesh.weights.resize(mesh.num_sets * nv * 4);
  for (int set = 0; set < mesh.num_sets; ++set) {
    for (size_t v = 0; v < nv; ++v) {
      for (int i = 0; i < 4; ++i) {
        const size_t from = v * kMaxSkinInfluences + set * 4 + i;
        const size_t to = (set * nv + v) * 4 + i;
        mesh.joints[to] = shape.skin_joints[from];
        mesh.weights[to] = shape.skin_weights[from];
      }
    }
  }
  return mesh;
}

}  // namespace mugl
