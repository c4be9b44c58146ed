#include "client/loadgen/request_record.h"

#include <string>

namespace mugl::loadgen {

RequestRecord::RequestRecord(const PlannedRequest& planned,
                             absl::Time scheduled_at)
    : plan(planned),
      scheduled(scheduled_at),
      received_(static_cast<size_t>(planned.count), 0) {}

void RequestRecord::BeginAttempt(int target_index) {
  attempt_targets.push_back(target_index);
  this_attempt_.assign(static_cast<size_t>(plan.count), 0);
  attempt_served_.reset();
}

void RequestRecord::RecordMotion(const v1::Motion& motion, absl::Time now) {
  RecordMotionFields(motion.index(), motion.class_id(), motion.seed(),
                     motion.model_version(), motion.model(), motion.version(),
                     now);
}

void RequestRecord::RecordMotionFields(int64_t index, int32_t class_id,
                                       uint64_t seed, absl::string_view version,
                                       absl::string_view model,
                                       int64_t model_number, absl::Time now) {
  if (!first_motion.has_value()) first_motion = now;
  if (index < 0 || index >= plan.count || seed != plan.seed ||
      class_id != plan.class_id) {
    ++invalid;
    return;
  }
  if (model_version != version) model_version = std::string(version);
  if (!attempt_served_.has_value()) {
    attempt_served_.emplace(std::string(model), model_number);
  } else if (attempt_served_->first != model ||
             attempt_served_->second != model_number) {
    mixed_versions = true;
  }
  ++motions_by_version[model_number];
  if (this_attempt_[index] != 0) {
    ++duplicated;
    return;
  }
  this_attempt_[index] = 1;
  if (received_[index] != 0) {
    ++redelivered;
    return;
  }
  received_[index] = 1;
  ++unique;
}

void RequestRecord::EndAttempt(const grpc::Status& status) {
  attempt_codes.push_back(status.error_code());
  final_code = status.error_code();
  final_message = status.error_message();
}

void RequestRecord::Finish(absl::Time now) { finished = now; }

std::vector<int64_t> RequestRecord::MissingIndices() const {
  std::vector<int64_t> missing_indices;
  for (size_t i = 0; i < received_.size(); ++i) {
    if (received_[i] == 0) missing_indices.push_back(static_cast<int64_t>(i));
  }
  return missing_indices;
}

}  // namespace mugl::loadgen
