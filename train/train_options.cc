#include "train/train_options.h"

#include "absl/strings/str_cat.h"

namespace mugl {

// Every field, once: the JSON form reads and writes exactly these.
// clang-format off
#define MUGL_TRAIN_FIELDS(X)                                                \
  X(data_path) X(out_dir) X(init_checkpoint) X(manifest_from) X(resume)     \
  X(model_version) X(seed) X(threads) X(epochs) X(batch_size) X(lr)         \
  X(weight_decay) X(beta1) X(beta2) X(adam_eps) X(lr_decay_after)           \
  X(lr_step) X(lr_gamma) X(lr_warmup_steps) X(kl_start) X(kl_stop)          \
  X(kl_cycles) X(kl_ratio) X(kl_early_epochs) X(kl_early_start)             \
  X(kl_early_max) X(w_local) X(w_6d) X(w_leg) X(w_root) X(w_seq)            \
  X(leg_classes) X(leg_joints) X(balance) X(z_pre_scale) X(freeze_prior)    \
  X(precise_bn_batches) X(precise_bn_source) X(average_checkpoints)         \
  X(forward) X(save_every) X(max_steps)
// clang-format on

nlohmann::json TrainOptionsToJson(const TrainOptions& o) {
  nlohmann::json j = nlohmann::json::object();
#define MUGL_TO_JSON(f) j[#f] = o.f;
  MUGL_TRAIN_FIELDS(MUGL_TO_JSON)
#undef MUGL_TO_JSON
  return j;
}

absl::StatusOr<TrainOptions> TrainOptionsFromJson(const nlohmann::json& j) {
  if (!j.is_object()) {
    return absl::InvalidArgumentError("training options: not a JSON object");
  }
  TrainOptions o;
  try {
#define MUGL_FROM_JSON(f) \
  if (j.contains(#f)) j.at(#f).get_to(o.f);
    MUGL_TRAIN_FIELDS(MUGL_FROM_JSON)
#undef MUGL_FROM_JSON
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("training options: ", e.what()));
  }
  return o;
}

absl::Status ValidateTrainOptions(const TrainOptions& o) {
  auto bad = [](const char* field, const std::string& why) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": ", why));
  };
  if (o.data_path.empty()) return bad("data", "required");
  if (o.threads < 1) return bad("threads", "must be at least 1");
  if (o.epochs < 0) return bad("epochs", "must be >= 0");
  if (o.batch_size < 2) return bad("batch-size", "must be at least 2");
  if (!(o.lr > 0)) return bad("lr", "must be positive");
  if (o.weight_decay < 0) return bad("weight-decay", "must be >= 0");
  if (o.lr_step < 1) return bad("lr-step", "must be at least 1");
  if (o.kl_cycles < 1) return bad("kl-cycles", "must be at least 1");
  if (!(o.kl_ratio > 0 && o.kl_ratio <= 1)) {
    return bad("kl-ratio", "must be in (0, 1]");
  }
  if (o.kl_early_epochs < 0) return bad("kl-early-epochs", "must be >= 0");
  if (o.lr_warmup_steps < 0) return bad("lr-warmup-steps", "must be >= 0");
  if (o.precise_bn_batches < 0) {
    return bad("precise-bn-batches", "must be >= 0");
  }
  if (!o.average_checkpoints.empty() && o.init_checkpoint.empty()) {
    return bad("average-checkpoints", "needs --init-checkpoint");
  }
  if (o.precise_bn_source != "posterior" && o.precise_bn_source != "prior") {
    return bad("precise-bn-source", "posterior or prior");
  }
  if (o.balance != "oversample" && o.balance != "none") {
    return bad("balance", "oversample or none");
  }
  if (o.forward != "fast" && o.forward != "modules") {
    return bad("forward", "fast or modules");
  }
  for (int j : o.leg_joints) {
    if (j < 0 || j >= 24) return bad("leg-joints", "each in 0..23");
  }
  if (o.save_every < 0) return bad("save-every", "must be >= 0");
  if (o.model_version.empty() || o.model_version.size() > 100) {
    return bad("model-version", "1..100 characters");
  }
  return absl::OkStatus();
}

}  // namespace mugl
