// Skeletons and rotations for the kinematics tests of motion/ and model/:
// the published rest pose (or a synthetic one with the same tree when
// ../shared is absent) and random rotation matrices. Test-only.
#ifndef MUGL_TESTS_COMMON_TEST_SKELETON_H_
#define MUGL_TESTS_COMMON_TEST_SKELETON_H_

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "motion/kinematics.h"
#include "motion/rotation.h"

namespace mugl::testing {

inline const std::string kSharedDir = MUGL_SHARED_DIR;

inline std::vector<int> MuglParents() {
  return std::vector<int>(kMuglParents, kMuglParents + kMuglNumJoints);
}

// skeleton.npy: a 128-byte header, then 24 x 3 little-endian float64. Empty if
// the file is absent.
inline std::vector<float> ReadRestPose() {
  std::ifstream in(kSharedDir + "/skeleton.npy", std::ios::binary);
  if (!in) return {};
  std::string bytes((std::istreambuf_iterator<char>(in)),
                    std::istreambuf_iterator<char>());
  if (bytes.size() != 128 + 72 * 8 ||
      bytes.find("'<f8'") == std::string::npos ||
      bytes.find("(24, 3)") == std::string::npos) {
    ADD_FAILURE() << "unexpected skeleton.npy layout";
    return {};
  }
  std::vector<float> rest(72);
  for (int i = 0; i < 72; ++i) {
    double v;
    std::memcpy(&v, bytes.data() + 128 + 8 * i, 8);
    rest[i] = static_cast<float>(v);
  }
  return rest;
}

// The real skeleton, or a synthetic one with the same tree if the file is
// absent (so the property tests run everywhere).
inline Skeleton TestSkeleton() {
  std::vector<float> rest = ReadRestPose();
  if (rest.empty()) {
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> u(-0.5f, 0.5f);
    rest.resize(72);
    for (float& v : rest) v = u(rng);
  }
  return *MakeSkeleton(rest, MuglParents());
}

inline void RandomRotmats(std::mt19937& rng, int count, float* r9) {
  std::normal_distribution<float> normal;
  for (int i = 0; i < count; ++i) {
    float q[4];
    for (float& v : q) v = normal(rng);
    QuaternionToRotmat(q, r9 + 9 * i);
  }
}

inline float Norm3(const float* a) {
  return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

}  // namespace mugl::testing

#endif  // MUGL_TESTS_COMMON_TEST_SKELETON_H_
