// Maximum mean discrepancy as the published metric code defines it
// (skelemoa/mugl metrics/metrics.py), for MMD-A and MMD-S:
//
//   k(a, b) = exp(-|a - b|^2 / h)                         (RBF, "bandwidth" h)
//   mmd(X, Y; h) = mean(k(X, X)) + mean(k(Y, Y)) - 2 mean(k(X, Y))
//       means over every pair, the diagonal included (the published
//       np.mean(kxx + kyy - 2 kxy), which needs |X| = |Y|; this form is the
//       same number then and defined for any sizes);
//   MMD-A(h) = mean over frames t of mmd(X_t, Y_t; h)      (per-frame poses)
//   MMD-S(h) = mmd(flatten(X), flatten(Y); h)               (whole sequences)
//   sweep: h = 10^j for j = -4 .. 9; r_j = max(r_{j-1}, value(h_j)) with
//       r_{-5} = 0 (a running maximum); the result is the mean of the 14 r_j.
//
// Beside it, the unbiased estimator (Gretton et al. 2012, MMD^2_u):
//   mmd_u(X, Y; h) = sum_{i != j} k(x_i, x_j) / (m (m - 1))
//                  + sum_{i != j} k(y_i, y_j) / (n (n - 1))
//                  - 2 mean over all m n pairs of k(x_i, y_j),
// the diagonal (k(x_i, x_i) = 1) left out of the within-set terms, so two
// samples of one distribution score about 0 at every bandwidth instead of
// the biased estimator's 1/m + 1/n floor at small ones. It goes through the
// same sweep: MMD-A_u(h) is the mean over frames of mmd_u, MMD-S_u(h) is
// mmd_u of the flattened sequences, and the 14 values are aggregated by the
// same running maximum starting at 0. A single bandwidth's mmd_u can be
// slightly negative (sampling noise around 0); the running maximum treats it
// as any value below the current maximum: it does not lower r_j, and below 0
// it leaves r_j at the starting 0. So the aggregated unbiased value is >= 0,
// and about 0 (not exactly) for two samples of one distribution. Needs at
// least 2 sequences in each set; with fewer the unbiased values are NaN.
//
// Who may call it: evaluation, tests. Pure; thread-safe (LibTorch's
// intra-op threads do the arithmetic, in double precision).
#ifndef MUGL_TRAIN_MMD_H_
#define MUGL_TRAIN_MMD_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace mugl {

// The published sweep's bandwidths, 1e-4 .. 1e9.
std::vector<double> PublishedBandwidths();

// The published aggregation of one value per bandwidth (in sweep order): the
// mean of the running maximum (starting from 0).
double AggregateSweep(absl::Span<const double> per_bandwidth);

struct MmdResult {
  std::vector<double> per_bandwidth;  // before aggregation
  double value = 0;                   // AggregateSweep(per_bandwidth)
  // The unbiased estimator, same bandwidths; NaN when m < 2 or n < 2.
  std::vector<double> per_bandwidth_unbiased;
  double value_unbiased = 0;  // AggregateSweep(per_bandwidth_unbiased)
};

// x: m sequences, y: n sequences, each frames x dim floats, row-major.
// InvalidArgument on empty sets or sizes that do not match.
absl::StatusOr<MmdResult> MmdA(absl::Span<const float> x, int m,
                               absl::Span<const float> y, int n, int frames,
                               int dim, const std::vector<double>& bandwidths);
absl::StatusOr<MmdResult> MmdS(absl::Span<const float> x, int m,
                               absl::Span<const float> y, int n, int frames,
                               int dim, const std::vector<double>& bandwidths);

}  // namespace mugl

#endif  // MUGL_TRAIN_MMD_H_
