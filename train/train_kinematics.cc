#include "train/train_kinematics.h"

#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>

#include <cmath>

#include "motion/rotation.h"

namespace mugl {
namespace {

constexpr int kMaxJoints = 64;

// The Gram-Schmidt map of one joint, with what its backward needs.
template <typename T>
struct Frame6d {
  T b1[3], b2[3], u[3];
  T n1, n2, d;
  bool clamp1, clamp2;  // the norm was clamped to eps (no normalising
                        // gradient through it)
};

template <typename T>
void GramSchmidt(const T* x, Frame6d<T>* f, T* r) {
  const T eps = static_cast<T>(kRot6dEps);
  const T a1[3] = {x[0], x[2], x[4]};
  const T a2[3] = {x[1], x[3], x[5]};
  T n1 = std::sqrt(a1[0] * a1[0] + a1[1] * a1[1] + a1[2] * a1[2]);
  f->clamp1 = !(n1 > eps);
  if (f->clamp1) n1 = eps;
  for (int k = 0; k < 3; ++k) f->b1[k] = a1[k] / n1;
  f->d = f->b1[0] * a2[0] + f->b1[1] * a2[1] + f->b1[2] * a2[2];
  for (int k = 0; k < 3; ++k) f->u[k] = a2[k] - f->d * f->b1[k];
  T n2 = std::sqrt(f->u[0] * f->u[0] + f->u[1] * f->u[1] + f->u[2] * f->u[2]);
  f->clamp2 = !(n2 > eps);
  if (f->clamp2) n2 = eps;
  for (int k = 0; k < 3; ++k) f->b2[k] = f->u[k] / n2;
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
void GramSchmidtBackward(const T* x, const Frame6d<T>& f, const T* gr, T* gx) {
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
  // b2 = u / max(|u|, eps).
  T gu[3];
  if (f.clamp2) {
    for (int k = 0; k < 3; ++k) gu[k] = gb2[k] / f.n2;
  } else {
    const T p = b2[0] * gb2[0] + b2[1] * gb2[1] + b2[2] * gb2[2];
    for (int k = 0; k < 3; ++k) gu[k] = (gb2[k] - p * b2[k]) / f.n2;
  }
  // u = a2 - (b1 . a2) b1.
  const T a2[3] = {x[1], x[3], x[5]};
  const T gd = -(gu[0] * b1[0] + gu[1] * b1[1] + gu[2] * b1[2]);
  T ga2[3];
  for (int k = 0; k < 3; ++k) {
    ga2[k] = gu[k] + gd * b1[k];
    gb1[k] += -f.d * gu[k] + gd * a2[k];
  }
  // b1 = a1 / max(|a1|, eps).
  T ga1[3];
  if (f.clamp1) {
    for (int k = 0; k < 3; ++k) ga1[k] = gb1[k] / f.n1;
  } else {
    const T p = b1[0] * gb1[0] + b1[1] * gb1[1] + b1[2] * gb1[2];
    for (int k = 0; k < 3; ++k) ga1[k] = (gb1[k] - p * b1[k]) / f.n1;
  }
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
void ChainForward(const T* r, const T* rest, const int* parents, int joints,
                  T* g, T* p) {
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

template <typename T>
void Forward(const Shape& s, const T* x, const T* rest, const int* parents,
             T* positions) {
  at::parallel_for(0, s.frames, 32, [&](int64_t begin, int64_t end) {
    T r[kMaxJoints * 9], g[kMaxJoints * 9];
    Frame6d<T> f;
    for (int64_t i = begin; i < end; ++i) {
      const T* xi = x + i * s.joints * 6;
      for (int j = 0; j < s.joints; ++j) GramSchmidt(xi + 6 * j, &f, r + 9 * j);
      ChainForward(r, rest + s.RestRow(i) * s.joints * 3, parents, s.joints, g,
                   positions + i * s.joints * 3);
    }
  });
}

template <typename T>
void Backward(const Shape& s, const T* x, const T* rest, const int* parents,
              const T* grad_positions, T* grad_x) {
  at::parallel_for(0, s.frames, 32, [&](int64_t begin, int64_t end) {
    T r[kMaxJoints * 9], g[kMaxJoints * 9], p[kMaxJoints * 3];
    T gg[kMaxJoints * 9], gpos[kMaxJoints * 3], gr[9];
    Frame6d<T> frames[kMaxJoints];
    for (int64_t i = begin; i < end; ++i) {
      const T* xi = x + i * s.joints * 6;
      const T* ri = rest + s.RestRow(i) * s.joints * 3;
      for (int j = 0; j < s.joints; ++j) {
        GramSchmidt(xi + 6 * j, &frames[j], r + 9 * j);
      }
      ChainForward(r, ri, parents, s.joints, g, p);
      for (int k = 0; k < s.joints * 3; ++k) {
        gpos[k] = grad_positions[i * s.joints * 3 + k];
      }
      for (int k = 0; k < s.joints * 9; ++k) gg[k] = 0;
      T* gxi = grad_x + i * s.joints * 6;
      // Children come after parents: walk back, pushing each joint's
      // gradient to its parent.
      for (int j = s.joints - 1; j >= 1; --j) {
        const int q = parents[j];
        const T* Gq = g + 9 * q;
        const T* Rj = r + 9 * j;
        const T* gGj = gg + 9 * j;
        T* gGq = gg + 9 * q;
        T o3[3];
        for (int a = 0; a < 3; ++a) o3[a] = ri[3 * j + a] - ri[3 * q + a];
        // G_j = G_q R_j: dR_j = G_q^T dG_j; dG_q += dG_j R_j^T.
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) {
            gr[3 * a + b] = Gq[a] * gGj[b] + Gq[3 + a] * gGj[3 + b] +
                            Gq[6 + a] * gGj[6 + b];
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
        GramSchmidtBackward(xi + 6 * j, frames[j], gr, gxi + 6 * j);
      }
      // G_0 = R_0 (p_0 = J_0 does not depend on R).
      GramSchmidtBackward(xi, frames[0], gg, gxi);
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
