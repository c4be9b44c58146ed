#include "train/train_kinematics.h"

#include <ATen/Parallel.h>

namespace mugl {
namespace {

constexpr int kMaxJoints = 64;

// Per frame: offsets o_0 = J_0, o_j = J_j - J_parent(j); G_0 = R_0, p_0 =
// J_0; G_j = G_p R_j, p_j = p_p + G_p o_j.
void ForwardFrame(const float* r, const float* rest, const int* parents,
                  int joints, float* g, float* p) {
  for (int k = 0; k < 9; ++k) g[k] = r[k];
  for (int a = 0; a < 3; ++a) p[a] = rest[a];
  for (int j = 1; j < joints; ++j) {
    const int q = parents[j];
    const float* gp = g + 9 * q;
    const float* rj = r + 9 * j;
    float o[3];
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

class FkFunction : public torch::autograd::Function<FkFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& rotmats,
                               const torch::Tensor& rest,
                               const std::vector<int>& parents) {
    const int64_t n = rotmats.size(0);
    const int joints = static_cast<int>(rotmats.size(1));
    torch::Tensor r = rotmats.contiguous();
    torch::Tensor o = rest.contiguous();
    torch::Tensor globals = torch::empty({n, joints, 3, 3}, r.options());
    torch::Tensor positions = torch::empty({n, joints, 3}, r.options());
    const float* rp = r.data_ptr<float>();
    const float* op = o.data_ptr<float>();
    float* gp = globals.data_ptr<float>();
    float* pp = positions.data_ptr<float>();
    at::parallel_for(0, n, 64, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) {
        ForwardFrame(rp + i * joints * 9, op + i * joints * 3, parents.data(),
                     joints, gp + i * joints * 9, pp + i * joints * 3);
      }
    });
    ctx->save_for_backward({r, o, globals});
    ctx->saved_data["parents"] =
        std::vector<int64_t>(parents.begin(), parents.end());
    return positions;
  }

  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grads) {
    auto saved = ctx->get_saved_variables();
    const torch::Tensor& r = saved[0];
    const torch::Tensor& o = saved[1];
    const torch::Tensor& globals = saved[2];
    const std::vector<int64_t> parents =
        ctx->saved_data["parents"].toIntVector();
    torch::Tensor grad_p = grads[0].contiguous();
    const int64_t n = r.size(0);
    const int joints = static_cast<int>(r.size(1));
    torch::Tensor grad_r = torch::empty_like(r);
    const float* rp = r.data_ptr<float>();
    const float* op = o.data_ptr<float>();
    const float* gp = globals.data_ptr<float>();
    const float* dp = grad_p.data_ptr<float>();
    float* out = grad_r.data_ptr<float>();
    at::parallel_for(0, n, 64, [&](int64_t begin, int64_t end) {
      float gg[kMaxJoints * 9];    // dL/dG_j
      float gpos[kMaxJoints * 3];  // dL/dp_j
      for (int64_t i = begin; i < end; ++i) {
        const float* R = rp + i * joints * 9;
        const float* rest = op + i * joints * 3;
        const float* G = gp + i * joints * 9;
        float* gR = out + i * joints * 9;
        for (int k = 0; k < joints * 3; ++k) gpos[k] = dp[i * joints * 3 + k];
        for (int k = 0; k < joints * 9; ++k) gg[k] = 0.0f;
        // Children come after parents: walk back, pushing each joint's
        // gradient to its parent.
        for (int j = joints - 1; j >= 1; --j) {
          const int q = static_cast<int>(parents[j]);
          const float* Gq = G + 9 * q;
          const float* Rj = R + 9 * j;
          const float* gGj = gg + 9 * j;
          float* gGq = gg + 9 * q;
          float o3[3];
          for (int a = 0; a < 3; ++a) o3[a] = rest[3 * j + a] - rest[3 * q + a];
          // G_j = G_q R_j: dR_j = G_q^T dG_j; dG_q += dG_j R_j^T.
          for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) {
              gR[9 * j + 3 * a + b] = Gq[a] * gGj[b] + Gq[3 + a] * gGj[3 + b] +
                                      Gq[6 + a] * gGj[6 + b];
              gGq[3 * a + b] += gGj[3 * a] * Rj[3 * b] +
                                gGj[3 * a + 1] * Rj[3 * b + 1] +
                                gGj[3 * a + 2] * Rj[3 * b + 2];
            }
          }
          // p_j = p_q + G_q o_j: dp_q += dp_j; dG_q += dp_j o_j^T.
          for (int a = 0; a < 3; ++a) {
            const float d = gpos[3 * j + a];
            gpos[3 * q + a] += d;
            for (int b = 0; b < 3; ++b) gGq[3 * a + b] += d * o3[b];
          }
        }
        // G_0 = R_0 (p_0 = J_0 does not depend on R).
        for (int k = 0; k < 9; ++k) gR[k] = gg[k];
      }
    });
    return {grad_r, torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor FastForwardKinematics(const torch::Tensor& rotmats,
                                    const torch::Tensor& rest_pose,
                                    const std::vector<int>& parents) {
  TORCH_CHECK(rotmats.dim() == 4 && rotmats.size(2) == 3 &&
                  rotmats.size(3) == 3 &&
                  rotmats.scalar_type() == torch::kFloat32,
              "FastForwardKinematics: rotmats must be float (N, J, 3, 3)");
  TORCH_CHECK(rest_pose.dim() == 3 && rest_pose.size(0) == rotmats.size(0) &&
                  rest_pose.size(1) == rotmats.size(1) &&
                  rest_pose.size(2) == 3,
              "FastForwardKinematics: rest_pose must be (N, J, 3)");
  const int64_t joints = rotmats.size(1);
  TORCH_CHECK(joints >= 1 && joints <= kMaxJoints &&
                  static_cast<int64_t>(parents.size()) == joints &&
                  parents[0] == -1,
              "FastForwardKinematics: bad parents");
  for (int64_t j = 1; j < joints; ++j) {
    TORCH_CHECK(parents[j] >= 0 && parents[j] < j,
                "FastForwardKinematics: parents[", j, "] out of order");
  }
  return FkFunction::apply(rotmats, rest_pose.detach().to(torch::kFloat32),
                           parents);
}

}  // namespace mugl
