// mugl-train's engine: trains a MUGL network on a data file (dataset.h) with
// the published recipe (train_options.h), writing native checkpoints
// (checkpoint.h) that the generator and the server load, a JSON-lines log of
// every epoch (out_dir/train.jsonl), and, next to each checkpoint, a
// "<checkpoint>.state" sidecar (optimizer state and the run's position) from
// which --resume continues the run exactly.
//
// Checkpoints: out_dir/epoch-NNNN.mugl every save_every epochs (NNNN =
// epochs done), out_dir/final.mugl at the end, and out_dir/
// stopped-eNNNN-sSSSSSS.mugl when Run stops early (stop flag or max_steps).
// With --precise-bn-batches the BatchNorm statistics of final.mugl are
// re-estimated first (batch_norm_statistics.h); the weights are unchanged.
// With --average-checkpoints (and --init-checkpoint) the run starts from the
// mean of those checkpoints' trained parameters and the init's.
// Provenance: kind "trained", source_file/source_sha256 = the data file,
// details = {options, epoch, step, global_step, init checkpoint, ...}.
//
// A run is a function of (data, options, seed, thread count): the epoch
// order comes from (seed, epoch), the reparameterisation noise from (seed,
// global step), so a resumed run repeats an uninterrupted one bit for bit.
//
// Data-parallel (given a ProcessGroup of W ranks, distributed.h): every rank
// runs a Trainer on the whole data file with the same options; batch_size is
// the global batch, of which rank r takes the contiguous shard [r*n/W,
// (r+1)*n/W) of each batch of n; the noise of a sample is the one a single
// process gives it; the loss is each rank's numerators over the global
// denominators (loss.h, LossDenominators) and the gradients are summed over
// the ranks; BatchNorm uses the global batch's statistics
// (sync_batch_norm.h). So W ranks follow one process's run up to the order
// of floating-point sums. At the start the ranks check that they agree
// (rank_agreement.h) and take rank 0's parameters; a stop on any rank stops
// all after the same step; only rank 0 writes (checkpoints, sidecars,
// train.jsonl). The state is independent of W: a run may resume with any W.
//
// Who may call it: mugl-train, benchmarks and tests. A Trainer is not
// synchronised: one thread drives Run; `stop` may be set from any thread or
// a signal handler. It sets LibTorch's global thread count. No LibTorch
// types in this header.
#ifndef MUGL_TRAIN_TRAINER_H_
#define MUGL_TRAIN_TRAINER_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "absl/status/statusor.h"
#include "train/train_options.h"

namespace mugl {

class ProcessGroup;  // distributed.h

struct LossValues {
  double total = 0, l3d = 0, l6d = 0, leg = 0, kl = 0, root = 0, seq = 0;
};

// What the progress callback sees after every step.
struct StepReport {
  int epoch = 0;  // 0-based
  int epochs = 0;
  int64_t step = 0;  // steps done in this epoch
  int64_t steps_per_epoch = 0;
  int64_t global_step = 0;
  double lr = 0;
  double kl_weight = 0;
  LossValues loss;                // this step's
  double samples_per_second = 0;  // this invocation so far
  double eta_seconds = 0;         // to the end of the run
  int world_size = 1;             // ranks training together
};

struct TrainSummary {
  std::string last_checkpoint;
  int epochs_done = 0;
  int64_t global_step = 0;
  bool stopped_early = false;
  LossValues last_epoch;  // means of the last completed epoch
  double samples_per_second = 0;
};

class Trainer {
 public:
  // Reads the data (and a checkpoint to start or resume from), checks the
  // options. Errors name the flag or file at fault. `group` (may be null:
  // one process) must outlive the Trainer; every rank calls Create, and an
  // error on any rank is every rank's ("rank 1: ...").
  static absl::StatusOr<std::unique_ptr<Trainer>> Create(
      const TrainOptions& options, ProcessGroup* group = nullptr);
  ~Trainer();

  // The options in force (after --resume restored the run's own).
  const TrainOptions& options() const;
  int64_t data_size() const;

  // Trains to the end (or until *stop is true or max_steps steps ran, then
  // saves a stopped-... checkpoint). `on_step` may be empty. Data-parallel:
  // *stop on any rank stops every rank after the same step; the reports
  // and the summary are the group's (global losses and samples/s) on every
  // rank.
  absl::StatusOr<TrainSummary> Run(
      const std::atomic<bool>* stop,
      const std::function<void(const StepReport&)>& on_step);

 private:
  struct Impl;
  explicit Trainer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Path of the optimizer-state sidecar of a checkpoint.
std::string TrainStatePath(const std::string& checkpoint_path);

// The options of the run that wrote `checkpoint` (from its sidecar), with
// resume = checkpoint and max_steps = -1: mugl-train starts from these and
// applies only the flags given on its command line.
absl::StatusOr<TrainOptions> ReadResumeOptions(const std::string& checkpoint);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAINER_H_
