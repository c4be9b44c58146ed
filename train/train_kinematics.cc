#include "train/train_kinematics.h"

#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>

#include <cmath>
#include <type_traits>

#include "motion/rotation.h"

namespace mugl {
namespace {

constexpr int kMaxJoints = 64;

// Frames are computed one by one (double, and the last few) or eight at a
// time as GCC vectors (float): the same operations lane by lane, so the
// kernels below are written once for both. Lanes(T) is 1 for scalars.
using Float8 = float __attribute__((vector_size(32)));
constexpr int kLanes = 8;

template <typename T>
struct IsLanes : std::false_type {};
template <>
struct IsLanes<Float8> : std::true_type {};

template <typename T>
inline T Sqrt(T v) {
  if constexpr (IsLanes<T>::value) {
    T r;
    for (int l = 0; l < kLanes; ++l) r[l] = __builtin_sqrtf(v[l]);
    return r;
  } else {
    return std::sqrt(v);
  }
}

// The comparison's result type: bool, or a lane mask.
template <typename T>
using Mask = decltype(T{} > T{});

template <typename T>
inline T Select(Mask<T> m, T a, T b) {
  return m ? a : b;
}

// The Gram-Schmidt map of one joint, with what its backward needs.
template <typename T>
struct Frame6d {
  T b1[3], b2[3];
  T n1, n2, d;
  Mask<T> keep1, keep2;  // the norm was above eps (else it was clamped to
                         // eps, and no normalising gradient flows through)
};

template <typename T>
inline void GramSchmidt(const T* x, Frame6d<T>* f, T* r) {
  const T eps = T{} + kRot6dEps;
  const T a1[3] = {x[0], x[2], x[4]};
  const T a2[3] = {x[1], x[3], x[5]};
  const T raw1 = Sqrt(a1[0] * a1[0] + a1[1] * a1[1] + a1[2] * a1[2]);
  f->keep1 = raw1 > eps;
  const T n1 = Select<T>(f->keep1, raw1, eps);
  for (int k = 0; k < 3; ++k) f->b1[k] = a1[k] / n1;
  f->d = f->b1[0] * a2[0] + f->b1[1] * a2[1] + f->b1[2] * a2[2];
  T u[3];
  for (int k = 0; k < 3; ++k) u[k] = a2[k] - f->d * f->b1[k];
  const T raw2 = Sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  f->keep2 = raw2 > eps;
  const T n2 = Select<T>(f->keep2, raw2, eps);
  for (int k = 0; k < 3; ++k) f->b2[k] = u[k] / n2;
  f->n1 = n1;
  f->n2 = n2;
  const T* b1 = f->b1;
  const T* b2 = f->b2;
  const T b3[3] = {b1[1] * b2[2] - b1[2] * b2[1], b1[2] * b2[0] - b1[0] * b2[2],
                   b1[0] * b2[1] - b1[1] * b2[0]};
  // Row-major 3 x 3 with columns b1, b2, b3.
  for (int k = 0; k < 3; ++k) {
    r[3 * k] = b1[k];
    r[3 * k + 1] = b2[k];
    r[3 * k + 2] = b3[k];
  }
}

// dL/dx from dL/dR (row-major) for one joint.
template <typename T>
inline void GramSchmidtBackward(const T* x, const Frame6d<T>& f, const T* gr,
                                T* gx) {
  const T* b1 = f.b1;
  const T* b2 = f.b2;
  T gb1[3], gb2[3];
  const T gb3[3] = {gr[2], gr[5], gr[8]};
  for (int k = 0; k < 3; ++k) {
    gb1[k] = gr[3 * k];
    gb2[k] = gr[3 * k + 1];
  }
  // b3 = b1 x b2: dL/db1 += b2 x g, dL/db2 += g x b1.
  gb1[0] += b2[1] * gb3[2] - b2[2] * gb3[1];
  gb1[1] += b2[2] * gb3[0] - b2[0] * gb3[2];
  gb1[2] += b2[0] * gb3[1] - b2[1] * gb3[0];
  gb2[0] += gb3[1] * b1[2] - gb3[2] * b1[1];
  gb2[1] += gb3[2] * b1[0] - gb3[0] * b1[2];
  gb2[2] += gb3[0] * b1[1] - gb3[1] * b1[0];
  const T zero = T{};
  // b2 = u / max(|u|, eps).
  const T p2 = Select<T>(
      f.keep2, b2[0] * gb2[0] + b2[1] * gb2[1] + b2[2] * gb2[2], zero);
  T gu[3];
  for (int k = 0; k < 3; ++k) gu[k] = (gb2[k] - p2 * b2[k]) / f.n2;
  // u = a2 - (b1 . a2) b1.
  const T a2[3] = {x[1], x[3], x[5]};
  const T gd = -(gu[0] * b1[0] + gu[1] * b1[1] + gu[2] * b1[2]);
  T ga2[3];
  for (int k = 0; k < 3; ++k) {
    ga2[k] = gu[k] + gd * b1[k];
    gb1[k] += -f.d * gu[k] + gd * a2[k];
  }
  // b1 = a1 / max(|a1|, eps).
  const T p1 = Select<T>(
      f.keep1, b1[0] * gb1[0] + b1[1] * gb1[1] + b1[2] * gb1[2], zero);
  T ga1[3];
  for (int k = 0; k < 3; ++k) ga1[k] = (gb1[k] - p1 * b1[k]) / f.n1;
  gx[0] = ga1[0];
  gx[2] = ga1[1];
  gx[4] = ga1[2];
  gx[1] = ga2[0];
  gx[3] = ga2[1];
  gx[5] = ga2[2];
}

// One person's frame: G_0 = R_0, p_0 = J_0; G_j = G_p R_j, p_j = p_p + G_p
// (J_j - J_p).
template <typename T>
inline void ChainForward(const T* r, const T* rest, const int* parents,
                         int joints, T* g, T* p) {
  for (int k = 0; k < 9; ++k) g[k] = r[k];
  for (int a = 0; a < 3; ++a) p[a] = rest[a];
  for (int j = 1; j < joints; ++j) {
    const int q = parents[j];
    const T* gp = g + 9 * q;
    const T* rj = r + 9 * j;
    T o[3];
    for (int a = 0; a < 3; ++a) o[a] = rest[3 * j + a] - rest[3 * q + a];
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        g[9 * j + 3 * a + b] = gp[3 * a] * rj[b] + gp[3 * a + 1] * rj[3 + b] +
                               gp[3 * a + 2] * rj[6 + b];
      }
      p[3 * j + a] = p[3 * q + a] + gp[3 * a] * o[0] + gp[3 * a + 1] * o[1] +
                     gp[3 * a + 2] * o[2];
    }
  }
}

struct Shape {
  int64_t frames;  // B * T * P person-frames
  int64_t t, people;
  int joints;
  // The rest pose row of person-frame i: sample i / (T P), person i % P.
  int64_t RestRow(int64_t i) const {
    return (i / (t * people)) * people + i % people;
  }
};

// One frame (T scalar) or eight (T = Float8): x, rest, grad in the
// lanes' layout (element k of lane l at [k][l]).
template <typename T>
inline void ForwardOne(const T* x, const T* rest, const int* parents,
                       int joints, T* positions) {
  T r[kMaxJoints * 9], g[kMaxJoints * 9];
  Frame6d<T> f;
  for (int j = 0; j < joints; ++j) GramSchmidt(x + 6 * j, &f, r + 9 * j);
  ChainForward(r, rest, parents, joints, g, positions);
}

template <typename T>
inline void BackwardOne(const T* x, const T* rest, const int* parents,
                        int joints, const T* grad_positions, T* grad_x) {
  T r[kMaxJoints * 9], g[kMaxJoints * 9], p[kMaxJoints * 3];
  T gg[kMaxJoints * 9], gpos[kMaxJoints * 3], gr[9];
  Frame6d<T> frames[kMaxJoints];
  for (int j = 0; j < joints; ++j)
    GramSchmidt(x + 6 * j, &frames[j], r + 9 * j);
  ChainForward(r, rest, parents, joints, g, p);
  for (int k = 0; k < joints * 3; ++k) gpos[k] = grad_positions[k];
  for (int k = 0; k < joints * 9; ++k) gg[k] = T{};
  // Children come after parents: walk back, pushing each joint's gradient
  // to its parent.
  for (int j = joints - 1; j >= 1; --j) {
    const int q = parents[j];
    const T* Gq = g + 9 * q;
    const T* Rj = r + 9 * j;
    const T* gGj = gg + 9 * j;
    T* gGq = gg + 9 * q;
    T o3[3];
    for (int a = 0; a < 3; ++a) o3[a] = rest[3 * j + a] - rest[3 * q + a];
    // G_j = G_q R_j: dR_j = G_q^T dG_j; dG_q += dG_j R_j^T.
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        gr[3 * a + b] =
            Gq[a] * gGj[b] + Gq[3 + a] * gGj[3 + b] + Gq[6 + a] * gGj[6 + b];
        gGq[3 * a + b] += gGj[3 * a] * Rj[3 * b] +
                          gGj[3 * a + 1] * Rj[3 * b + 1] +
                          gGj[3 * a + 2] * Rj[3 * b + 2];
      }
    }
    // p_j = p_q + G_q o_j: dp_q += dp_j; dG_q += dp_j o_j^T.
    for (int a = 0; a < 3; ++a) {
      const T d = gpos[3 * j + a];
      gpos[3 * q + a] += d;
      for (int b = 0; b < 3; ++b) gGq[3 * a + b] += d * o3[b];
    }
    GramSchmidtBackward(x + 6 * j, frames[j], gr, grad_x + 6 * j);
  }
  // G_0 = R_0 (p_0 = J_0 does not depend on R).
  GramSchmidtBackward(x, frames[0], gg, grad_x);
}

// Eight frames' rows (n numbers each) into lanes, and back.
inline void ToLanes(const float* const* rows, int n, Float8* out) {
  for (int k = 0; k < n; ++k) {
    for (int l = 0; l < kLanes; ++l) out[k][l] = rows[l][k];
  }
}
inline void FromLanes(const Float8* in, int n, float* const* rows) {
  for (int k = 0; k < n; ++k) {
    for (int l = 0; l < kLanes; ++l) rows[l][k] = in[k][l];
  }
}

template <typename T>
void Forward(const Shape& s, const T* x, const T* rest, const int* parents,
             T* positions) {
  const int j = s.joints;
  at::parallel_for(0, s.frames, 32, [&](int64_t begin, int64_t end) {
    int64_t i = begin;
    if constexpr (std::is_same_v<T, float>) {
      Float8 xl[kMaxJoints * 6], rl[kMaxJoints * 3], pl[kMaxJoints * 3];
      const float* xr[kLanes];
      const float* rr[kLanes];
      float* pr[kLanes];
      for (; i + kLanes <= end; i += kLanes) {
        for (int l = 0; l < kLanes; ++l) {
          xr[l] = x + (i + l) * j * 6;
          rr[l] = rest + s.RestRow(i + l) * j * 3;
          pr[l] = positions + (i + l) * j * 3;
        }
        ToLanes(xr, j * 6, xl);
        ToLanes(rr, j * 3, rl);
        ForwardOne(xl, rl, parents, j, pl);
        FromLanes(pl, j * 3, pr);
      }
    }
    for (; i < end; ++i) {
      ForwardOne(x + i * j * 6, rest + s.RestRow(i) * j * 3, parents, j,
                 positions + i * j * 3);
    }
  });
}

template <typename T>
void Backward(const Shape& s, const T* x, const T* rest, const int* parents,
              const T* grad_positions, T* grad_x) {
  const int j = s.joints;
  at::parallel_for(0, s.frames, 32, [&](int64_t begin, int64_t end) {
    int64_t i = begin;
    if constexpr (std::is_same_v<T, float>) {
      Float8 xl[kMaxJoints * 6], rl[kMaxJoints * 3], gpl[kMaxJoints * 3];
      Float8 gxl[kMaxJoints * 6];
      const float* xr[kLanes];
      const float* rr[kLanes];
      const float* gr[kLanes];
      float* gxr[kLanes];
      for (; i + kLanes <= end; i += kLanes) {
        for (int l = 0; l < kLanes; ++l) {
          xr[l] = x + (i + l) * j * 6;
          rr[l] = rest + s.RestRow(i + l) * j * 3;
          gr[l] = grad_positions + (i + l) * j * 3;
          gxr[l] = grad_x + (i + l) * j * 6;
        }
        ToLanes(xr, j * 6, xl);
        ToLanes(rr, j * 3, rl);
        ToLanes(gr, j * 3, gpl);
        BackwardOne(xl, rl, parents, j, gpl, gxl);
        FromLanes(gxl, j * 6, gxr);
      }
    }
    for (; i < end; ++i) {
      BackwardOne(x + i * j * 6, rest + s.RestRow(i) * j * 3, parents, j,
                  grad_positions + i * j * 3, grad_x + i * j * 6);
    }
  });
}

Shape ShapeOf(const torch::Tensor& rot6d, int joints) {
  Shape s;
  s.joints = joints;
  s.t = rot6d.size(1);
  s.people = rot6d.size(2) / (joints * 6);
  s.frames = rot6d.size(0) * s.t * s.people;
  return s;
}

class Rot6dFkFunction : public torch::autograd::Function<Rot6dFkFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& rot6d,
                               const torch::Tensor& rest,
                               const std::vector<int>& parents) {
    torch::Tensor x = rot6d.contiguous();
    torch::Tensor o = rest.contiguous();
    const int joints = static_cast<int>(parents.size());
    const Shape s = ShapeOf(x, joints);
    torch::Tensor positions =
        torch::empty({x.size(0), s.t, s.people * joints * 3}, x.options());
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "Rot6dForwardKinematics", [&] {
      Forward<scalar_t>(s, x.data_ptr<scalar_t>(), o.data_ptr<scalar_t>(),
                        parents.data(), positions.data_ptr<scalar_t>());
    });
    ctx->save_for_backward({x, o});
    ctx->saved_data["parents"] =
        std::vector<int64_t>(parents.begin(), parents.end());
    return positions;
  }

  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grads) {
    auto saved = ctx->get_saved_variables();
    const torch::Tensor& x = saved[0];
    const torch::Tensor& o = saved[1];
    const std::vector<int64_t> p64 = ctx->saved_data["parents"].toIntVector();
    const std::vector<int> parents(p64.begin(), p64.end());
    const Shape s = ShapeOf(x, static_cast<int>(parents.size()));
    torch::Tensor grad_p = grads[0].contiguous();
    torch::Tensor grad_x = torch::empty_like(x);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "Rot6dForwardKinematics", [&] {
      Backward<scalar_t>(s, x.data_ptr<scalar_t>(), o.data_ptr<scalar_t>(),
                         parents.data(), grad_p.data_ptr<scalar_t>(),
                         grad_x.data_ptr<scalar_t>());
    });
    return {grad_x, torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor Rot6dForwardKinematics(const torch::Tensor& rot6d,
                                     const torch::Tensor& rest_pose,
                                     const std::vector<int>& parents) {
  const int64_t joints = static_cast<int64_t>(parents.size());
  TORCH_CHECK(joints >= 1 && joints <= kMaxJoints && parents[0] == -1,
              "Rot6dForwardKinematics: bad parents");
  for (int64_t j = 1; j < joints; ++j) {
    TORCH_CHECK(parents[j] >= 0 && parents[j] < j,
                "Rot6dForwardKinematics: parents[", j, "] out of order");
  }
  TORCH_CHECK(rot6d.dim() == 3 && rot6d.size(2) > 0 &&
                  rot6d.size(2) % (joints * 6) == 0,
              "Rot6dForwardKinematics: rot6d must be (B, T, P * J * 6), got ",
              rot6d.sizes());
  const int64_t people = rot6d.size(2) / (joints * 6);
  TORCH_CHECK(rest_pose.dim() == 2 && rest_pose.size(0) == rot6d.size(0) &&
                  rest_pose.size(1) == people * joints * 3,
              "Rot6dForwardKinematics: rest_pose must be (B, P * J * 3), got ",
              rest_pose.sizes());
  TORCH_CHECK(rot6d.scalar_type() == torch::kFloat32 ||
                  rot6d.scalar_type() == torch::kFloat64,
              "Rot6dForwardKinematics: rot6d must be float or double");
  return Rot6dFkFunction::apply(
      rot6d, rest_pose.detach().to(rot6d.scalar_type()), parents);
}

}  // namespace mugl
