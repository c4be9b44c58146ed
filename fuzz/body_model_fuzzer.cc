// Fuzzes the SMPL-X body-model reader (and through it the .npz reader's
// stored and deflated paths) and, for a model it accepts, the body-shape fit
// and one skinning.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "motion/body/body_model.h"
#include "motion/body/body_shape.h"
#include "motion/kinematics.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  absl::StatusOr<mugl::SmplxBodyModel> model = mugl::ParseSmplxBodyModel(
      absl::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
  if (!model.ok()) return 0;
  std::vector<float> rest(mugl::kMuglNumJoints * 3);
  for (size_t i = 0; i < rest.size(); ++i) rest[i] = 0.01f * (i % 7);
  absl::StatusOr<mugl::Skeleton> skeleton = mugl::MakeSkeleton(
      rest, std::vector<int>(mugl::kMuglParents,
                             mugl::kMuglParents + mugl::kMuglNumJoints));
  absl::StatusOr<mugl::BodyShape> shape =
      mugl::FitBodyShape(*model, *skeleton, 1);
  if (!shape.ok()) return 0;
  std::vector<float> identity(mugl::kMuglNumJoints * 9, 0.0f);
  for (int j = 0; j < mugl::kMuglNumJoints; ++j) {
    identity[j * 9] = identity[j * 9 + 4] = identity[j * 9 + 8] = 1;
  }
  const float zero[3] = {0, 0, 0};
  std::vector<float> vertices;
  mugl::SkinBodyShape(*shape, identity.data(), zero, &vertices);
  return 0;
}
