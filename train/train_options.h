// Every choice of a training run, with the published recipe's values as
// defaults (ARCHITECTURE.md, "Training recipe"; the published trainer's
// pose.py and utils/util.py), and its JSON form for provenance and resume.
// Plain value type; any code may use it; no LibTorch.
#ifndef MUGL_TRAIN_TRAIN_OPTIONS_H_
#define MUGL_TRAIN_TRAIN_OPTIONS_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace mugl {

struct TrainOptions {
  // Inputs and outputs.
  std::string data_path;        // HDF5 training file (dataset.h)
  std::string out_dir = ".";    // checkpoints and train.jsonl go here
  std::string init_checkpoint;  // fine-tune from these weights; empty:
                                // from scratch
  std::string manifest_from;    // manifest (classes, skeleton, viewpoints)
                                // from this checkpoint; default: the init
                                // checkpoint's, else a synthetic one with
                                // the data's first rest pose
  std::string resume;           // a checkpoint written by a run, with its
                                // .state sidecar: continue that run exactly
  std::string model_version = "mugl-trained";  // prefix; "-e<E>-s<S>" added

  // Reproducibility and resources.
  uint64_t seed = 0;
  int threads = 2;

  // The published recipe.
  int epochs = 200;
  int batch_size = 100;
  double lr = 0.015;
  double weight_decay = 0.001;
  double beta1 = 0.9, beta2 = 0.999, adam_eps = 1e-8;
  int lr_decay_after = 20;  // StepLR stepped after each epoch e > this
  int lr_step = 10;
  double lr_gamma = 0.5;
  // Not in the published recipe (0: off): the learning rate rises linearly
  // over the first lr_warmup_steps steps of the run (global step g gets
  // (g + 1) / lr_warmup_steps of the schedule's rate).
  int lr_warmup_steps = 0;
  double kl_start = 0.0, kl_stop = 0.1;  // cyclical KL weight, per epoch
  int kl_cycles = 8;
  double kl_ratio = 0.6;
  // Not in the published recipe (0 epochs: off): for the first
  // kl_early_epochs epochs the same cyclical KL weight runs from
  // kl_early_start to kl_early_max instead, so that z carries little while
  // the decoders learn what the class alone decides (docs/training.md).
  int kl_early_epochs = 0;
  double kl_early_start = 0.2, kl_early_max = 1.0;
  double w_local = 10.0, w_6d = 10.0, w_leg = 30.0, w_root = 1.0, w_seq = 2.0;
  std::vector<int> leg_classes = {56, 57, 58, 59, 98, 99, 101};
  std::vector<int> leg_joints = {1, 2, 4, 5, 7, 8, 10, 11};
  std::string balance = "oversample";  // or "none"
  // z_pre of a from-scratch run is standard normal times this (the
  // published Model's 1 / sqrt(K * Z)).
  double z_pre_scale = 0.0048656184010095185;
  // Not in the published recipe (false: the prior is trained): leave z_pre,
  // the mixture prior's means and variances, out of the optimizer, so it
  // keeps its initial value (docs/training.md: the published weights' prior
  // is still at its initialisation).
  bool freeze_prior = false;
  // Not in the published recipe (0: the running statistics as training left
  // them): before final.mugl is written, every BatchNorm's running mean and
  // variance become their plain average over this many batches of the
  // training data, forward in training mode without a step
  // (batch_norm_statistics.h); the weights are unchanged.
  int precise_bn_batches = 0;
  // The latents of that pass: "posterior" (the encoder's, as in training)
  // or "prior" (drawn from the mixture prior, as the generator draws them:
  // the decoder's statistics then are those of generation).
  std::string precise_bn_source = "posterior";
  // Not in the published recipe (empty: off): with init_checkpoint, the run
  // starts from the mean of the init checkpoint's trained parameters and
  // these checkpoints' (the same network; fairseq's average_checkpoints):
  // the BatchNorm running statistics stay the init checkpoint's, so
  // re-estimate them (precise_bn_batches) for the averaged weights.
  std::vector<std::string> average_checkpoints;

  // Mechanics.
  std::string forward = "fast";  // "fast" (train_forward.h) or "modules"
  int save_every = 10;           // epochs between checkpoints (0: only the
                                 // end)
  int64_t max_steps = -1;        // stop (and save) after this many steps of
                                 // this invocation; -1: no limit
};

nlohmann::json TrainOptionsToJson(const TrainOptions& options);
// Reads TrainOptionsToJson's form; missing keys keep their defaults.
absl::StatusOr<TrainOptions> TrainOptionsFromJson(const nlohmann::json& json);
// InvalidArgument naming the first bad field.
absl::Status ValidateTrainOptions(const TrainOptions& options);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_OPTIONS_H_
