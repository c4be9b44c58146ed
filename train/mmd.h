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
