#include "train/mmd.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "model/torch_guard.h"

namespace mugl {
namespace {

// Squared distances between the rows of a (B, m, d) and b (B, n, d).
torch::Tensor SquaredDistances(const torch::Tensor& a, const torch::Tensor& b) {
  torch::Tensor aa = (a * a).sum(-1);  // (B, m)
  torch::Tensor bb = (b * b).sum(-1);  // (B, n)
  torch::Tensor ab = torch::bmm(a, b.transpose(1, 2));
  return (aa.unsqueeze(2) + bb.unsqueeze(1) - 2.0 * ab).clamp_min(0.0);
}

// Sum over each (B, k, k) matrix's elements off the diagonal: (B,).
torch::Tensor OffDiagonalSum(const torch::Tensor& k) {
  return k.sum({1, 2}) - k.diagonal(0, 1, 2).sum(-1);
}

// x (B, m, d), y (B, n, d): the biased and the unbiased mmd for each
// bandwidth, each averaged over B.
void PerBandwidth(const torch::Tensor& x, const torch::Tensor& y,
                  const std::vector<double>& bandwidths, MmdResult* r) {
  torch::NoGradGuard no_grad;
  const torch::Tensor dxx = SquaredDistances(x, x);
  const torch::Tensor dyy = SquaredDistances(y, y);
  const torch::Tensor dxy = SquaredDistances(x, y);
  const double m = static_cast<double>(x.size(1));
  const double n = static_cast<double>(y.size(1));
  for (double h : bandwidths) {
    const torch::Tensor kxx = torch::exp(dxx / -h);
    const torch::Tensor kyy = torch::exp(dyy / -h);
    const torch::Tensor kxy_mean = torch::exp(dxy / -h).mean({1, 2});
    torch::Tensor v = kxx.mean({1, 2}) + kyy.mean({1, 2}) - 2.0 * kxy_mean;
    r->per_bandwidth.push_back(v.mean().item<double>());
    if (m < 2 || n < 2) {
      r->per_bandwidth_unbiased.push_back(std::nan(""));
      continue;
    }
    torch::Tensor u = OffDiagonalSum(kxx) / (m * (m - 1)) +
                      OffDiagonalSum(kyy) / (n * (n - 1)) - 2.0 * kxy_mean;
    r->per_bandwidth_unbiased.push_back(u.mean().item<double>());
  }
  r->value = AggregateSweep(r->per_bandwidth);
  r->value_unbiased = AggregateSweep(r->per_bandwidth_unbiased);
}

absl::Status CheckSizes(absl::Span<const float> x, int m,
                        absl::Span<const float> y, int n, int frames, int dim) {
  if (m < 1 || n < 1 || frames < 1 || dim < 1) {
    return absl::InvalidArgumentError("MMD needs non-empty sets");
  }
  if (x.size() != static_cast<size_t>(m) * frames * dim ||
      y.size() != static_cast<size_t>(n) * frames * dim) {
    return absl::InvalidArgumentError(absl::StrCat("MMD: want ", m, " and ", n,
                                                   " sequences of ", frames,
                                                   " x ", dim, " values"));
  }
  return absl::OkStatus();
}

torch::Tensor AsDouble(absl::Span<const float> v, int count, int frames,
                       int dim) {
  return torch::from_blob(const_cast<float*>(v.data()), {count, frames, dim},
                          torch::kFloat32)
      .to(torch::kFloat64);
}

}  // namespace

std::vector<double> PublishedBandwidths() {
  std::vector<double> out;
  for (int j = -4; j < 10; ++j) out.push_back(std::pow(10.0, j));
  return out;
}

double AggregateSweep(absl::Span<const double> per_bandwidth) {
  if (per_bandwidth.empty()) return 0.0;
  double running = 0.0, sum = 0.0;
  for (double v : per_bandwidth) {
    if (std::isnan(v)) return std::nan("");
    if (v > running) running = v;
    sum += running;
  }
  return sum / per_bandwidth.size();
}

absl::StatusOr<MmdResult> MmdA(absl::Span<const float> x, int m,
                               absl::Span<const float> y, int n, int frames,
                               int dim, const std::vector<double>& bandwidths) {
  if (absl::Status s = CheckSizes(x, m, y, n, frames, dim); !s.ok()) return s;
  return RunTorchGuarded("MMD-A", [&]() -> absl::StatusOr<MmdResult> {
    // Frames become the batch: (T, m, d) against (T, n, d).
    torch::Tensor a = AsDouble(x, m, frames, dim).transpose(0, 1).contiguous();
    torch::Tensor b = AsDouble(y, n, frames, dim).transpose(0, 1).contiguous();
    MmdResult r;
    PerBandwidth(a, b, bandwidths, &r);
    return r;
  });
}

absl::StatusOr<MmdResult> MmdS(absl::Span<const float> x, int m,
                               absl::Span<const float> y, int n, int frames,
                               int dim, const std::vector<double>& bandwidths) {
  if (absl::Status s = CheckSizes(x, m, y, n, frames, dim); !s.ok()) return s;
  return RunTorchGuarded("MMD-S", [&]() -> absl::StatusOr<MmdResult> {
    torch::Tensor a = AsDouble(x, m, frames, dim).reshape({1, m, frames * dim});
    torch::Tensor b = AsDouble(y, n, frames, dim).reshape({1, n, frames * dim});
    MmdResult r;
    PerBandwidth(a, b, bandwidths, &r);
    return r;
  });
}

}  // namespace mugl
