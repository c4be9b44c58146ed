#include "motion/export/bone_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "motion/kinematics.h"

namespace mugl {
namespace {

using Vec3 = std::array<double, 3>;

constexpr double kMinBoneLength = 1e-3;   // metres: shorter bones get no box
constexpr double kLeafStubLength = 0.05;  // metres, when a leaf has no bone
constexpr double kWidthPerLength = 0.18;  // half-width at the wide end
constexpr double kMinHalfWidth = 0.015;   // metres
constexpr double kMaxHalfWidth = 0.05;    // metres
constexpr double kTaper = 0.6;            // narrow end / wide end

Vec3 Sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 Add(const Vec3& a, const Vec3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
Vec3 Scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double Dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
          a[0] * b[1] - a[1] * b[0]};
}
double Length(const Vec3& a) { return std::sqrt(Dot(a, a)); }
Vec3 Normalized(const Vec3& a) { return Scale(a, 1.0 / Length(a)); }

Vec3 RestJoint(const Skeleton& skeleton, int j) {
  const float* p = skeleton.rest_pose.data() + j * 3;
  return {p[0], p[1], p[2]};
}

// Appends one flat quad (corners in any cyclic order) facing away from
// `centre`.
void AppendQuad(std::array<Vec3, 4> corners, const Vec3& centre, int joint,
                BoneMesh* mesh) {
  Vec3 normal = Cross(Sub(corners[1], corners[0]), Sub(corners[2], corners[0]));
  const Vec3 face_centre = Scale(
      Add(Add(corners[0], corners[1]), Add(corners[2], corners[3])), 0.25);
  if (Dot(normal, Sub(face_centre, centre)) < 0) {
    std::swap(corners[1], corners[3]);
    normal = Scale(normal, -1);
  }
  normal = Normalized(normal);
  const uint16_t first = static_cast<uint16_t>(mesh->num_vertices());
  for (const Vec3& c : corners) {
    for (int k = 0; k < 3; ++k) {
      mesh->positions.push_back(static_cast<float>(c[k]));
      mesh->normals.push_back(static_cast<float>(normal[k]));
    }
    mesh->joints.insert(mesh->joints.end(),
                        {static_cast<uint8_t>(joint), 0, 0, 0});
    mesh->weights.insert(mesh->weights.end(), {1.0f, 0.0f, 0.0f, 0.0f});
  }
  for (int k : {0, 1, 2, 0, 2, 3}) {
    mesh->indices.push_back(static_cast<uint16_t>(first + k));
  }
}

// A box from `from` (half-width `wide`) to `to` (half-width kTaper * wide),
// skinned to `joint`.
void AppendTaperedBox(const Vec3& from, const Vec3& to, int joint,
                      BoneMesh* mesh) {
  const Vec3 axis = Sub(to, from);
  const double length = Length(axis);
  if (length < kMinBoneLength) return;
  const Vec3 d = Scale(axis, 1.0 / length);
  // A helper axis far from d, then two unit vectors across the bone.
  Vec3 helper = {0, 0, 0};
  int least = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::fabs(d[k]) < std::fabs(d[least])) least = k;
  }
  helper[least] = 1;
  const Vec3 u = Normalized(Cross(d, helper));
  const Vec3 v = Cross(d, u);
  const double wide =
      std::clamp(kWidthPerLength * length, kMinHalfWidth, kMaxHalfWidth);
  const double widths[2] = {wide, kTaper * wide};
  const Vec3 ends[2] = {from, to};
  // ring[e][c]: corner c of end e, going round the axis.
  std::array<std::array<Vec3, 4>, 2> ring;
  const double su[4] = {1, -1, -1, 1};
  const double sv[4] = {1, 1, -1, -1};
  for (int e = 0; e < 2; ++e) {
    for (int c = 0; c < 4; ++c) {
      ring[e][c] = Add(ends[e], Add(Scale(u, su[c] * widths[e]),
                                    Scale(v, sv[c] * widths[e])));
    }
  }
  const Vec3 centre = Scale(Add(from, to), 0.5);
  for (int c = 0; c < 4; ++c) {
    const int n = (c + 1) % 4;
    AppendQuad({ring[0][c], ring[0][n], ring[1][n], ring[1][c]}, centre, joint,
               mesh);
  }
  AppendQuad(ring[0], centre, joint, mesh);
  AppendQuad(ring[1], centre, joint, mesh);
}

}  // namespace

BoneMesh MakeBoneMesh(const Skeleton& skeleton) {
  BoneMesh mesh;
  const int joints = skeleton.num_joints();
  std::vector<bool> has_child(joints, false);
  for (int j = 1; j < joints; ++j) {
    const int parent = skeleton.parents[j];
    has_child[parent] = true;
    AppendTaperedBox(RestJoint(skeleton, parent), RestJoint(skeleton, j),
                     parent, &mesh);
  }
  for (int j = 0; j < joints; ++j) {
    if (has_child[j]) continue;
    const Vec3 at = RestJoint(skeleton, j);
    Vec3 stub = {0, kLeafStubLength, 0};
    if (j > 0) {
      const Vec3 bone = Sub(at, RestJoint(skeleton, skeleton.parents[j]));
      if (Length(bone) * 0.5 >= kMinBoneLength) stub = Scale(bone, 0.5);
    }
    AppendTaperedBox(at, Add(at, stub), j, &mesh);
  }
  return mesh;
}

}  // namespace mugl
