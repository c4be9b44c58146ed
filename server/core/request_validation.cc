#include "server/core/request_validation.h"

#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/random/random.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/synchronization/mutex.h"

namespace mugl::server {
namespace {

constexpr int kSuggestedNames = 3;

// The name as it may appear in a message: printable ASCII, at most 64 bytes.
std::string Printable(absl::string_view text) {
  std::string out;
  for (char c : text.substr(0, 64)) {
    const unsigned char u = static_cast<unsigned char>(c);
    out.push_back(u >= 0x20 && u < 0x7f ? c : '?');
  }
  if (text.size() > 64) out.append("...");
  return out;
}

}  // namespace

absl::StatusOr<GenerationRequest> ValidateGenerateRequest(
    const v1::GenerateRequest& request, const LoadedModel& model,
    const RequestLimits& limits, absl::FunctionRef<uint64_t()> pick_seed) {
  GenerationRequest out;
  const int num_classes = model.generator->num_classes();
  switch (request.action_case()) {
    case v1::GenerateRequest::kClassId:
      if (request.class_id() < 0 || request.class_id() >= num_classes) {
        return absl::InvalidArgumentError(
            absl::StrCat("class_id: ", request.class_id(),
                         " is out of range [0, ", num_classes - 1, "]"));
      }
      out.class_id = request.class_id();
      break;
    case v1::GenerateRequest::kClassName: {
      const std::string& name = request.class_name();
      if (name.size() > static_cast<size_t>(limits.max_class_name_bytes)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "class_name: longer than ", limits.max_class_name_bytes, " bytes"));
      }
      std::optional<int> id = model.classes.FindByName(name);
      if (!id.has_value()) {
        std::vector<std::string> closest =
            model.classes.Closest(name, kSuggestedNames);
        return absl::InvalidArgumentError(
            absl::StrCat("class_name: unknown class \"", Printable(name),
                         "\"; closest: \"", absl::StrJoin(closest, "\", \""),
                         "\" (ListActions lists them all)"));
      }
      out.class_id = *id;
      break;
    }
    case v1::GenerateRequest::ACTION_NOT_SET:
      return absl::InvalidArgumentError(
          "class_id or class_name: one of them must be set");
  }
  if (request.count() < 1 || request.count() > limits.max_count) {
    return absl::InvalidArgumentError(absl::StrCat("count: ", request.count(),
                                                   " is out of range [1, ",
                                                   limits.max_count, "]"));
  }
  out.count = request.count();
  const int num_viewpoints = model.generator->num_viewpoints();
  if (request.viewpoint() < 0 || request.viewpoint() >= num_viewpoints) {
    return absl::InvalidArgumentError(
        absl::StrCat("viewpoint: ", request.viewpoint(),
                     " is out of range [0, ", num_viewpoints - 1, "]"));
  }
  out.viewpoint = request.viewpoint();
  switch (request.frame()) {
    case v1::COORDINATE_FRAME_CAMERA:
      out.options.frame = CoordinateFrame::kCamera;
      break;
    case v1::COORDINATE_FRAME_Y_UP_CENTERED:
      out.options.frame = CoordinateFrame::kYUpCentered;
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(
          "frame: unknown CoordinateFrame value ", request.frame()));
  }
  out.options.upsample = request.upsample();
  out.options.include_rotations = request.include_rotations();
  out.seed = request.seed() != 0 ? request.seed() : pick_seed();
  return out;
}

uint64_t PickRandomSeed() {
  static absl::Mutex mu(absl::kConstInit);
  static absl::BitGen* bitgen ABSL_GUARDED_BY(mu) = new absl::BitGen();
  absl::MutexLock lock(&mu);
  uint64_t seed = 0;
  while (seed == 0) seed = absl::Uniform<uint64_t>(*bitgen);
  return seed;
}

}  // namespace mugl::server
