#include "motion/export/euler.h"

#include <cmath>

namespace mugl {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

}  // namespace

void QuaternionToRotmatF64(const float* wxyz, double* r9) {
  double w = wxyz[0], x = wxyz[1], y = wxyz[2], z = wxyz[3];
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (!(norm > 0)) {
    w = 1;
    x = y = z = 0;
  } else {
    w /= norm;
    x /= norm;
    y /= norm;
    z /= norm;
  }
  r9[0] = 1 - 2 * (y * y + z * z);
  r9[1] = 2 * (x * y - w * z);
  r9[2] = 2 * (x * z + w * y);
  r9[3] = 2 * (x * y + w * z);
  r9[4] = 1 - 2 * (x * x + z * z);
  r9[5] = 2 * (y * z - w * x);
  r9[6] = 2 * (x * z - w * y);
  r9[7] = 2 * (y * z + w * x);
  r9[8] = 1 - 2 * (x * x + y * y);
}

void RotmatToEulerZXY(const double* r9, double* zxy_degrees) {
  // Rz Rx Ry = [[cz cy - sz sx sy, -sz cx, cz sy + sz sx cy],
  //             [sz cy + cz sx sy,  cz cx, sz sy - cz sx cy],
  //             [-cx sy,            sx,    cx cy]].
  const double cx = std::hypot(r9[1], r9[4]);
  const double x = std::atan2(r9[7], cx);
  double z, y;
  if (cx > 1e-9) {
    z = std::atan2(-r9[1], r9[4]);
    y = std::atan2(-r9[6], r9[8]);
  } else {
    // cx = 0: R = Rz(z) Rx(+-90) Ry(y) only fixes z -+ y; take y = 0, so
    // R = Rz Rx, whose first column is (cz, sz, 0).
    y = 0;
    z = std::atan2(r9[3], r9[0]);
  }
  zxy_degrees[0] = z * kRadToDeg;
  zxy_degrees[1] = x * kRadToDeg;
  zxy_degrees[2] = y * kRadToDeg;
}

}  // namespace mugl
