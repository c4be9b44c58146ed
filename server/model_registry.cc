#include "server/model_registry.h"

#include <cmath>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "motion/motion.h"
#include "server/log.h"

namespace mugl::server {

absl::Status MapLoadError(const absl::Status& error, const std::string& path) {
  const std::string message =
      absl::StrCat("checkpoint \"", path, "\": ", error.message());
  switch (error.code()) {
    case absl::StatusCode::kInvalidArgument:
      return absl::InvalidArgumentError(message);
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kDataLoss:
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kOutOfRange:
    default:
      return absl::FailedPreconditionError(message);
  }
}

ModelRegistry::ModelRegistry(ModelRegistryOptions options,
                             ServerMetrics* metrics)
    : options_(std::move(options)), metrics_(metrics) {}

std::shared_ptr<const LoadedModel> ModelRegistry::Current() const {
  absl::MutexLock lock(&mu_);
  return current_;
}

absl::Status ModelRegistry::WarmUp(const Generator& generator) const {
  // Cycle through classes, viewpoints and every output option so that each
  // code path has run once before the model takes traffic.
  std::vector<MotionSpec> specs;
  const int n = std::max(1, options_.warmup_motions);
  for (int i = 0; i < n; ++i) {
    MotionSpec spec;
    spec.class_id = (i * 37) % generator.num_classes();
    spec.viewpoint = i % generator.num_viewpoints();
    spec.seed = 0x5eed + i;
    spec.index = i;
    spec.options.upsample = (i % 2) == 1;
    spec.options.frame =
        (i % 4) >= 2 ? CoordinateFrame::kYUpCentered : CoordinateFrame::kCamera;
    spec.options.include_rotations = true;
    specs.push_back(spec);
  }
  absl::StatusOr<std::vector<Motion>> motions = generator.Generate(specs);
  if (!motions.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("warm-up batch failed: ", motions.status().message()));
  }
  for (const Motion& motion : *motions) {
    if (motion.num_frames < 1 || motion.joints.empty()) {
      return absl::FailedPreconditionError(
          "warm-up batch failed: a motion has no frames");
    }
    for (float v : motion.joints) {
      if (!std::isfinite(v)) {
        return absl::FailedPreconditionError(
            "warm-up batch failed: non-finite joint positions");
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const LoadedModel>> ModelRegistry::Load(
    const std::string& path) {
  absl::MutexLock load_lock(&load_mu_);
  const absl::Time start = absl::Now();
  LogEvent(LogLevel::kInfo, "model_load_started", {{"path", path}});
  auto fail = [&](const absl::Status& error) {
    const absl::Status status = MapLoadError(error, path);
    if (metrics_ != nullptr)
      metrics_->RecordModelLoad(false, absl::Now() - start);
    LogEvent(LogLevel::kError, "model_load_failed",
             {{"path", path},
              {"code", absl::StatusCodeToString(status.code())},
              {"error", status.message()}});
    return status;
  };

  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Load(path, options_.generator_options);
  if (!generator.ok()) return fail(generator.status());
  const absl::Status warm = WarmUp(**generator);
  if (!warm.ok()) return fail(warm);

  auto model = std::make_shared<const LoadedModel>(std::move(*generator), path,
                                                   absl::Now(), ++loads_);
  std::shared_ptr<const LoadedModel> previous;
  {
    absl::MutexLock lock(&mu_);
    previous = std::move(current_);
    current_ = model;
  }
  const absl::Duration took = absl::Now() - start;
  if (metrics_ != nullptr) {
    metrics_->RecordModelLoad(true, took);
    metrics_->SetCurrentModel(model->model_version(),
                              model->generator->content_checksum());
  }
  LogEvent(LogLevel::kInfo, "model_swapped",
           {{"path", path},
            {"model_version", model->model_version()},
            {"checksum", model->generator->content_checksum()},
            {"serial", model->serial},
            {"previous_version",
             previous ? previous->model_version() : std::string("none")},
            {"load_seconds", absl::ToDoubleSeconds(took)}});
  if (options_.on_swap) options_.on_swap(*model);
  return model;
}

}  // namespace mugl::server
