#include "server/core/request_validation.h"

#include <cstdint>
#include <optional>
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

absl::StatusOr<int> ResolveRequestClass(bool has_id, int32_t class_id,
                                        bool has_name,
                                        const std::string& class_name,
                                        const LoadedModel& model,
                                        const RequestLimits& limits,
                                        absl::string_view field_prefix) {
  const int num_classes = model.generator->num_classes();
  if (has_id) {
    if (class_id < 0 || class_id >= num_classes) {
      return absl::InvalidArgumentError(
          absl::StrCat(field_prefix, "class_id: ", class_id,
                       " is out of range [0, ", num_classes - 1, "]"));
    }
    return class_id;
  }
  if (has_name) {
    if (class_name.size() > static_cast<size_t>(limits.max_class_name_bytes)) {
      return absl::InvalidArgumentError(
          absl::StrCat(field_prefix, "class_name: longer than ",
                       limits.max_class_name_bytes, " bytes"));
    }
    std::optional<int> id = model.classes.FindByName(class_name);
    if (!id.has_value()) {
      std::vector<std::string> closest =
          model.classes.Closest(class_name, kSuggestedNames);
      return absl::InvalidArgumentError(absl::StrCat(
          field_prefix, "class_name: unknown class \"", Printable(class_name),
          "\"; closest: \"", absl::StrJoin(closest, "\", \""),
          "\" (ListActions lists them all)"));
    }
    return *id;
  }
  return absl::InvalidArgumentError(
      absl::StrCat(field_prefix, "class_id or ", field_prefix,
                   "class_name: one of them must be set"));
}

absl::Status ValidateOutputFields(int32_t viewpoint, v1::CoordinateFrame frame,
                                  bool upsample, bool include_rotations,
                                  const LoadedModel& model, int* viewpoint_out,
                                  OutputOptions* options_out) {
  const int num_viewpoints = model.generator->num_viewpoints();
  if (viewpoint < 0 || viewpoint >= num_viewpoints) {
    return absl::InvalidArgumentError(absl::StrCat("viewpoint: ", viewpoint,
                                                   " is out of range [0, ",
                                                   num_viewpoints - 1, "]"));
  }
  *viewpoint_out = viewpoint;
  switch (frame) {
    case v1::COORDINATE_FRAME_CAMERA:
      options_out->frame = CoordinateFrame::kCamera;
      break;
    case v1::COORDINATE_FRAME_Y_UP_CENTERED:
      options_out->frame = CoordinateFrame::kYUpCentered;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("frame: unknown CoordinateFrame value ", frame));
  }
  options_out->upsample = upsample;
  options_out->include_rotations = include_rotations;
  return absl::OkStatus();
}

absl::StatusOr<GenerationRequest> ValidateGenerateRequest(
    const v1::GenerateRequest& request, const LoadedModel& model,
    const RequestLimits& limits, absl::FunctionRef<uint64_t()> pick_seed) {
  GenerationRequest out;
  absl::StatusOr<int> class_id = ResolveRequestClass(
      request.action_case() == v1::GenerateRequest::kClassId,
      request.class_id(),
      request.action_case() == v1::GenerateRequest::kClassName,
      request.class_name(), model, limits, "");
  if (!class_id.ok()) return class_id.status();
  out.class_id = *class_id;
  if (request.count() < 1 || request.count() > limits.max_count) {
    return absl::InvalidArgumentError(absl::StrCat("count: ", request.count(),
                                                   " is out of range [1, ",
                                                   limits.max_count, "]"));
  }
  out.count = request.count();
  absl::Status output = ValidateOutputFields(
      request.viewpoint(), request.frame(), request.upsample(),
      request.include_rotations(), model, &out.viewpoint, &out.options);
  if (!output.ok()) return output;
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
