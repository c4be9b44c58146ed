#include "train/pose_loss.h"

#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>

#include <cmath>

namespace mugl {
namespace {

constexpr double kMaskEps = 1e-7;  // the published 10e-8
constexpr int kPositions = 144;    // 2 people x 24 joints x 3
constexpr int kPersonPositions = 72;
constexpr int kRot6d = 288;
constexpr int kJoints6d = 48;  // 2 people x 24 joints

template <typename T>
T Sign(T v) {
  return static_cast<T>((v > 0) - (v < 0));
}

struct Dims {
  int64_t b, t;
};

// Per sample: [L_3d numerator p1, p2, L_6d numerator, leg numerator, leg
// mask sum].
constexpr int kPartials = 5;

template <typename T>
void Forward(const Dims& d, const T* r, const T* p, const T* tr, const T* tp,
             const T* m, const bool* leg_joint, double* partial) {
  at::parallel_for(0, d.b, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      double p1 = 0, p2 = 0, r6 = 0, leg = 0, leg_mask = 0;
      for (int64_t t = 0; t < d.t; ++t) {
        const int64_t f = i * d.t + t;
        const T* mf = m + f * kPositions;
        const T* pf = p + f * kPositions;
        const T* tpf = tp + f * kPositions;
        T s1 = 0, s2 = 0;
        for (int k = 0; k < kPersonPositions; ++k) {
          s1 += std::abs(pf[k] - tpf[k]) * mf[k];
        }
        for (int k = kPersonPositions; k < kPositions; ++k) {
          s2 += std::abs(pf[k] - tpf[k]) * mf[k];
        }
        p1 += s1;
        p2 += s2;
        const T* rf = r + f * kRot6d;
        const T* trf = tr + f * kRot6d;
        T s6 = 0, sl = 0, ml = 0;
        for (int j = 0; j < kJoints6d; ++j) {
          T sj = 0, mj = 0;
          for (int c = 0; c < 6; ++c) {
            const T mk = mf[3 * j + c / 2];
            sj += std::abs(rf[6 * j + c] - trf[6 * j + c]) * mk;
            mj += mk;
          }
          s6 += sj;
          if (leg_joint[j]) {
            sl += sj;
            ml += mj;
          }
        }
        r6 += s6;
        leg += sl;
        leg_mask += ml;
      }
      double* out = partial + i * kPartials;
      out[0] = p1;
      out[1] = p2;
      out[2] = r6;
      out[3] = leg;
      out[4] = leg_mask;
    }
  });
}

template <typename T>
void Backward(const Dims& d, const T* r, const T* p, const T* tr, const T* tp,
              const T* m, const bool* leg_joint, const double* leg_scale,
              double g1, double g2, double g6, T* gr, T* gp) {
  at::parallel_for(0, d.b, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const T a6 = static_cast<T>(g6);
      const T al = static_cast<T>(leg_scale[i]);
      for (int64_t t = 0; t < d.t; ++t) {
        const int64_t f = i * d.t + t;
        const T* mf = m + f * kPositions;
        const T* pf = p + f * kPositions;
        const T* tpf = tp + f * kPositions;
        T* gpf = gp + f * kPositions;
        for (int k = 0; k < kPositions; ++k) {
          const T scale = static_cast<T>(k < kPersonPositions ? g1 : g2);
          gpf[k] = Sign(pf[k] - tpf[k]) * mf[k] * scale;
        }
        const T* rf = r + f * kRot6d;
        const T* trf = tr + f * kRot6d;
        T* grf = gr + f * kRot6d;
        for (int j = 0; j < kJoints6d; ++j) {
          const T scale = leg_joint[j] ? a6 + al : a6;
          for (int c = 0; c < 6; ++c) {
            grf[6 * j + c] = Sign(rf[6 * j + c] - trf[6 * j + c]) *
                             mf[3 * j + c / 2] * scale;
          }
        }
      }
    }
  });
}

class PoseLossFunction : public torch::autograd::Function<PoseLossFunction> {
 public:
  static torch::Tensor forward(
      torch::autograd::AutogradContext* ctx, const torch::Tensor& rot6d,
      const torch::Tensor& positions, const torch::Tensor& target_rot6d,
      const torch::Tensor& target_positions, const torch::Tensor& mask,
      const torch::Tensor& leg_weight, const torch::Tensor& leg_joint,
      const std::vector<double>& norms) {
    const Dims d{rot6d.size(0), rot6d.size(1)};
    torch::Tensor r = rot6d.contiguous(), p = positions.contiguous();
    torch::Tensor tr = target_rot6d.contiguous();
    torch::Tensor tp = target_positions.contiguous();
    torch::Tensor m = mask.contiguous();
    std::vector<double> partial(static_cast<size_t>(d.b) * kPartials);
    AT_DISPATCH_FLOATING_TYPES(r.scalar_type(), "PoseLossTerms", [&] {
      Forward<scalar_t>(d, r.data_ptr<scalar_t>(), p.data_ptr<scalar_t>(),
                        tr.data_ptr<scalar_t>(), tp.data_ptr<scalar_t>(),
                        m.data_ptr<scalar_t>(), leg_joint.data_ptr<bool>(),
                        partial.data());
    });
    const double den1 = norms[0] + kMaskEps, den2 = norms[1] + kMaskEps;
    const double den6 = 2 * (norms[0] + norms[1]) + kMaskEps;
    const double batch = norms[2];
    const auto lw = leg_weight.to(torch::kFloat64).contiguous();
    const double* lwp = lw.data_ptr<double>();
    double n1 = 0, n2 = 0, n6 = 0, leg = 0;
    // d L_leg / d (sample i's leg numerator).
    torch::Tensor leg_scale = torch::zeros({d.b}, torch::kFloat64);
    double* ls = leg_scale.data_ptr<double>();
    for (int64_t i = 0; i < d.b; ++i) {
      const double* q = partial.data() + i * kPartials;
      n1 += q[0];
      n2 += q[1];
      n6 += q[2];
      ls[i] = lwp[i] / (batch * (q[4] + kMaskEps));
      leg += q[3] * ls[i];
    }
    ctx->save_for_backward({r, p, tr, tp, m, leg_joint, leg_scale});
    ctx->saved_data["den1"] = den1;
    ctx->saved_data["den2"] = den2;
    ctx->saved_data["den6"] = den6;
    return torch::tensor({n1 / den1 + n2 / den2, n6 / den6, leg},
                         torch::kFloat64)
        .to(r.scalar_type());
  }

  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grads) {
    auto s = ctx->get_saved_variables();
    const torch::Tensor &r = s[0], &p = s[1], &tr = s[2], &tp = s[3], &m = s[4];
    const torch::Tensor& leg_joint = s[5];
    const torch::Tensor& leg_scale = s[6];
    const torch::Tensor g = grads[0].to(torch::kFloat64).contiguous();
    const double* gv = g.data_ptr<double>();
    const double g3 = gv[0], g6 = gv[1], gl = gv[2];
    const double den1 = ctx->saved_data["den1"].toDouble();
    const double den2 = ctx->saved_data["den2"].toDouble();
    const double den6 = ctx->saved_data["den6"].toDouble();
    torch::Tensor scaled = (leg_scale * gl).contiguous();
    const Dims d{r.size(0), r.size(1)};
    torch::Tensor gr = torch::empty_like(r), gp = torch::empty_like(p);
    AT_DISPATCH_FLOATING_TYPES(r.scalar_type(), "PoseLossTerms", [&] {
      Backward<scalar_t>(d, r.data_ptr<scalar_t>(), p.data_ptr<scalar_t>(),
                         tr.data_ptr<scalar_t>(), tp.data_ptr<scalar_t>(),
                         m.data_ptr<scalar_t>(), leg_joint.data_ptr<bool>(),
                         scaled.data_ptr<double>(), g3 / den1, g3 / den2,
                         g6 / den6, gr.data_ptr<scalar_t>(),
                         gp.data_ptr<scalar_t>());
    });
    return {gr,
            gp,
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor(),
            torch::Tensor()};
  }
};

}  // namespace

torch::Tensor PoseLossTerms(const torch::Tensor& rot6d,
                            const torch::Tensor& positions,
                            const torch::Tensor& target_rot6d,
                            const torch::Tensor& target_positions,
                            const torch::Tensor& mask,
                            const torch::Tensor& leg_weight,
                            const std::vector<int>& leg_joints,
                            const PoseLossNormalizers& normalizers) {
  TORCH_CHECK(rot6d.dim() == 3 && rot6d.size(2) == kRot6d,
              "PoseLossTerms: rot6d must be (B, T, 288), got ", rot6d.sizes());
  const int64_t b = rot6d.size(0), t = rot6d.size(1);
  TORCH_CHECK(target_rot6d.sizes() == rot6d.sizes(),
              "PoseLossTerms: target_rot6d must be ", rot6d.sizes());
  for (const torch::Tensor* x : {&positions, &target_positions, &mask}) {
    TORCH_CHECK(x->dim() == 3 && x->size(0) == b && x->size(1) == t &&
                    x->size(2) == kPositions,
                "PoseLossTerms: positions, targets and mask must be (", b, ", ",
                t, ", 144), got ", x->sizes());
  }
  TORCH_CHECK(leg_weight.dim() == 1 && leg_weight.size(0) == b,
              "PoseLossTerms: leg_weight must be (B)");
  const auto type = rot6d.scalar_type();
  TORCH_CHECK(type == torch::kFloat32 || type == torch::kFloat64,
              "PoseLossTerms: float or double");
  torch::Tensor flags = torch::zeros({kJoints6d}, torch::kBool);
  for (int j : leg_joints) {
    TORCH_CHECK(j >= 0 && j < kJoints6d / 2, "PoseLossTerms: leg joint ", j,
                " out of range");
    flags[j] = true;
    flags[j + kJoints6d / 2] = true;
  }
  TORCH_CHECK(normalizers.batch > 0, "PoseLossTerms: batch must be > 0");
  return PoseLossFunction::apply(
      rot6d, positions, target_rot6d.detach().to(type),
      target_positions.detach().to(type), mask.detach().to(type),
      leg_weight.detach(), flags,
      std::vector<double>{normalizers.mask_p1, normalizers.mask_p2,
                          normalizers.batch});
}

}  // namespace mugl
