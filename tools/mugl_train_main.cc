// mugl-train: trains a MUGL checkpoint on an HDF5 data file with the
// published recipe (every choice a flag, published values as defaults).
//
//   mugl-train --data data.train.h5 --out-dir runs/a --threads 2 --seed 1
//   mugl-train --resume runs/a/stopped-e0003-s000120.mugl   # continue
//   mugl-train --data d.h5 --init-checkpoint weights/mugl-official-199.mugl
//       --epochs 5 --out-dir runs/finetune
//   mugl-train --data d.h5 --out-dir runs/b --repository /models --model mugl
//       # final.mugl also becomes the next version of /models/mugl
//
// Ctrl-C (or SIGTERM) saves a checkpoint (with its .state sidecar) and
// exits; a second one exits at once. See docs/training.md.
//
// Data-parallel: run N copies with torchrun's environment (MASTER_ADDR,
// MASTER_PORT, WORLD_SIZE, RANK; docs/training.md, "Distributed training"),
//   torchrun --nproc-per-node 2 --no-python build/tools/mugl-train --data ...
// Rank 0 prints the progress and writes; the other ranks print only errors.
//
// OpenMP threads that spin while waiting ruin throughput on a shared
// machine (a descheduled thread keeps the others spinning), so unless
// OMP_WAIT_POLICY is set the tool re-executes itself once with
// OMP_WAIT_POLICY=PASSIVE and (unless set) OPENBLAS_THREAD_TIMEOUT=4
// (libgomp and OpenBLAS read them only at start-up).
#include <sys/ioctl.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

#include "CLI/CLI.hpp"
#include "train/allocator_tuning.h"
#include "train/distributed.h"
#include "train/repository_publish.h"
#include "train/train_options.h"
#include "train/train_progress.h"
#include "train/trainer.h"

namespace {

std::atomic<bool> g_stop{false};

void OnStopSignal(int signal) {
  g_stop.store(true);
  std::signal(signal, SIG_DFL);  // a second one ends the process
}

int TerminalWidth() {
  struct winsize size;
  if (ioctl(STDERR_FILENO, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) {
    return size.ws_col;
  }
  return 120;
}

// --resume's value, looked for before parsing so that the run's own options
// become the defaults of every flag.
std::string FindResume(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--resume") == 0 && i + 1 < argc) {
      return argv[i + 1];
    }
    if (std::strncmp(argv[i], "--resume=", 9) == 0) return argv[i] + 9;
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  mugl::TuneAllocatorForTraining();
  if (std::getenv("OMP_WAIT_POLICY") == nullptr) {
    setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    // OpenBLAS's workers likewise spin for 2^28 cycles after each product
    // unless told to sleep sooner (4 = 2^4, its minimum): measured, a
    // 2-thread step's CPU time 270 -> 150 ms, its wall time 135 -> 110 ms.
    setenv("OPENBLAS_THREAD_TIMEOUT", "4", 0);
    execv("/proc/self/exe", argv);  // returns only on failure: go on
  }
  absl::StatusOr<mugl::DistributedEnv> env = mugl::ReadDistributedEnv();
  if (!env.ok()) {
    std::cerr << "mugl-train: " << env.status().message() << "\n";
    return 1;
  }
  // Errors of rank r > 0 say which rank they come from.
  const std::string me =
      env->distributed() && env->rank > 0
          ? "mugl-train (rank " + std::to_string(env->rank) + "): "
          : "mugl-train: ";
  mugl::TrainOptions o;
  const std::string resume = FindResume(argc, argv);
  if (!resume.empty()) {
    absl::StatusOr<mugl::TrainOptions> saved = mugl::ReadResumeOptions(resume);
    if (!saved.ok()) {
      std::cerr << me << "--resume: " << saved.status().message() << "\n";
      return 1;
    }
    o = *saved;
  }
  CLI::App app{
      "Trains a MUGL checkpoint (native format) on an HDF5 data file with the "
      "published recipe. Defaults are the published values."};
  bool quiet = false;
  app.add_option("--data", o.data_path,
                 "Training data, HDF5 in the published layout")
      ->capture_default_str();
  app.add_option("--out-dir", o.out_dir,
                 "Folder for checkpoints and train.jsonl")
      ->capture_default_str();
  app.add_option("--init-checkpoint", o.init_checkpoint,
                 "Fine-tune from this checkpoint (default: from scratch)");
  app.add_option("--manifest-from", o.manifest_from,
                 "Take classes, skeleton and viewpoints from this checkpoint");
  app.add_option("--resume", o.resume,
                 "Continue the run that wrote this checkpoint (needs its "
                 ".state file); flags given override the run's own");
  app.add_option("--model-version", o.model_version,
                 "Version prefix; -e<epoch>-s<step> is appended")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "Seed of init, order and noise")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "CPU threads")->capture_default_str();
  app.add_option("--epochs", o.epochs,
                 "0: no step, only the run's end (--precise-bn-batches, "
                 "final.mugl), e.g. on an --init-checkpoint")
      ->capture_default_str();
  app.add_option("--batch-size", o.batch_size)->capture_default_str();
  app.add_option("--lr", o.lr, "Adam learning rate")->capture_default_str();
  app.add_option("--weight-decay", o.weight_decay, "Adam L2 weight decay")
      ->capture_default_str();
  app.add_option("--beta1", o.beta1)->capture_default_str();
  app.add_option("--beta2", o.beta2)->capture_default_str();
  app.add_option("--adam-eps", o.adam_eps)->capture_default_str();
  app.add_option("--lr-decay-after", o.lr_decay_after,
                 "The step schedule steps after each epoch e > this (0-based)")
      ->capture_default_str();
  app.add_option("--lr-step", o.lr_step, "Scheduler steps per decay")
      ->capture_default_str();
  app.add_option("--lr-gamma", o.lr_gamma, "Decay factor")
      ->capture_default_str();
  app.add_option("--lr-warmup-steps", o.lr_warmup_steps,
                 "Not published (0: off): the learning rate rises linearly "
                 "over the run's first N steps")
      ->capture_default_str();
  app.add_option("--kl-start", o.kl_start)->capture_default_str();
  app.add_option("--kl-max", o.kl_stop, "Cyclical KL weight's top")
      ->capture_default_str();
  app.add_option("--kl-cycles", o.kl_cycles, "KL cycles per epoch")
      ->capture_default_str();
  app.add_option("--kl-ratio", o.kl_ratio,
                 "Fraction of each cycle over which the KL weight rises")
      ->capture_default_str();
  app.add_option("--kl-early-epochs", o.kl_early_epochs,
                 "Not published (0: off): the first N epochs' cyclical KL "
                 "weight runs from --kl-early-start to --kl-early-max")
      ->capture_default_str();
  app.add_option("--kl-early-start", o.kl_early_start)->capture_default_str();
  app.add_option("--kl-early-max", o.kl_early_max)->capture_default_str();
  app.add_option("--w-local", o.w_local, "Weight of (3d + w6d*6d + wleg*leg)")
      ->capture_default_str();
  app.add_option("--w-6d", o.w_6d)->capture_default_str();
  app.add_option("--w-leg", o.w_leg)->capture_default_str();
  app.add_option("--w-root", o.w_root)->capture_default_str();
  app.add_option("--w-seq", o.w_seq)->capture_default_str();
  app.add_option("--leg-classes", o.leg_classes, "Classes of the leg loss")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--leg-joints", o.leg_joints,
                 "Joints (of each person) of the leg loss")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--balance", o.balance,
                 "oversample (every class as often as the largest) or none")
      ->capture_default_str()
      ->check(CLI::IsMember({"oversample", "none"}));
  app.add_option("--z-pre-scale", o.z_pre_scale,
                 "From scratch: z_pre = N(0, 1) * this")
      ->capture_default_str();
  app.add_flag("--freeze-prior", o.freeze_prior,
               "Not published (off): z_pre, the mixture prior, is not "
               "trained and keeps its initial value");
  app.add_option("--precise-bn-batches", o.precise_bn_batches,
                 "Not published (0: off): before final.mugl, every "
                 "BatchNorm's running statistics become their average over "
                 "N training batches (no step)")
      ->capture_default_str();
  app.add_option("--precise-bn-source", o.precise_bn_source,
                 "The latents of that pass: posterior (the encoder's) or "
                 "prior (as generation draws them)")
      ->capture_default_str()
      ->check(CLI::IsMember({"posterior", "prior"}));
  app.add_option("--average-checkpoints", o.average_checkpoints,
                 "Not published (none): with --init-checkpoint, start from "
                 "the mean of its trained parameters and these checkpoints' "
                 "(comma-separated; BatchNorm statistics stay the init "
                 "checkpoint's: add --precise-bn-batches)")
      ->delimiter(',');
  app.add_option("--forward", o.forward,
                 "fast (training-speed one-channel blocks) or modules")
      ->capture_default_str()
      ->check(CLI::IsMember({"fast", "modules"}));
  app.add_option("--save-every", o.save_every,
                 "Epochs between checkpoints (0: only at the end)")
      ->capture_default_str();
  app.add_option("--max-steps", o.max_steps,
                 "Stop and save after this many steps (-1: no limit)")
      ->capture_default_str();
  std::string repository, model;
  app.add_option("--repository", repository,
                 "Model repository (mugl-server --model_repository): the "
                 "final checkpoint is also added to DIR/<--model> as its next "
                 "version, atomically");
  app.add_option("--model", model,
                 "Model name in --repository ([A-Za-z0-9._-], 1-128 bytes)");
  app.add_flag("--quiet", quiet, "No progress output");
  mugl::DistributedTimeouts timeouts;
  app.add_option("--dist-connect-timeout", timeouts.connect_seconds,
                 "Data-parallel (WORLD_SIZE > 1): seconds to reach the "
                 "rendezvous and for every rank to arrive")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--dist-timeout", timeouts.collective_seconds,
                 "Data-parallel: seconds one collective (a step's "
                 "all-reduce, a checkpoint's agreement) may wait for a peer")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  if (absl::Status target = mugl::ValidatePublishTarget(repository, model);
      !target.ok()) {
    std::cerr << me << target.message() << "\n";
    return 1;
  }
  const bool lead = env->rank == 0;  // prints progress, writes, publishes
  if (!lead) quiet = true;
  if (env->distributed() && o.forward != "fast") {
    std::cerr << me << "--forward " << o.forward
              << " is not supported with WORLD_SIZE > 1: use --forward fast\n";
    return 1;
  }
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  std::unique_ptr<mugl::ProcessGroup> group;
  if (env->distributed()) {
    absl::StatusOr<std::unique_ptr<mugl::ProcessGroup>> connected =
        mugl::ProcessGroup::Connect(*env, timeouts);
    if (!connected.ok()) {
      std::cerr << me << connected.status().message() << "\n";
      return 1;
    }
    group = std::move(*connected);
  }

  absl::StatusOr<std::unique_ptr<mugl::Trainer>> trainer =
      mugl::Trainer::Create(o, group.get());
  if (!trainer.ok()) {
    std::cerr << me << trainer.status().message() << "\n";
    return 1;
  }
  const bool tty = isatty(STDERR_FILENO) && !quiet;
  if (lead) {
    std::cerr << "mugl-train: " << (*trainer)->data_size() << " samples, "
              << o.threads << " threads";
    if (env->distributed()) {
      std::cerr << " per rank, " << env->world_size << " ranks (global batch "
                << o.batch_size << ")";
    }
    std::cerr << ", writing to " << o.out_dir << "\n";
  }
  auto last_print = std::chrono::steady_clock::now();
  auto on_step = [&](const mugl::StepReport& r) {
    if (quiet) return;
    const auto now = std::chrono::steady_clock::now();
    const bool epoch_end = r.step == r.steps_per_epoch;
    if (tty) {
      if (epoch_end || now - last_print > std::chrono::milliseconds(200)) {
        std::cerr << "\r\033[K" << mugl::FormatProgress(r, TerminalWidth())
                  << (epoch_end ? "\n" : "") << std::flush;
        last_print = now;
      }
    } else if (epoch_end) {
      std::cerr << mugl::FormatProgress(r, 0) << "\n";
    }
  };
  absl::StatusOr<mugl::TrainSummary> summary =
      (*trainer)->Run(&g_stop, on_step);
  if (tty) std::cerr << "\n";
  if (!summary.ok()) {
    std::cerr << me << summary.status().message() << "\n";
    return 1;
  }
  if (!lead) return 0;
  std::cout << summary->last_checkpoint << "\n";
  std::cerr << "mugl-train: " << (summary->stopped_early ? "stopped" : "done")
            << " after " << summary->epochs_done << " epochs, "
            << summary->global_step << " steps ("
            << static_cast<int>(summary->samples_per_second)
            << " samples/s); checkpoint " << summary->last_checkpoint << "\n";
  if (summary->stopped_early) {
    std::cerr << "mugl-train: continue with --resume "
              << summary->last_checkpoint
              << (env->distributed() ? " (with any number of ranks)" : "")
              << "\n";
    if (!repository.empty()) {
      std::cerr << "mugl-train: not added to " << repository
                << " (the run stopped early; the resumed run adds its final "
                   "checkpoint)\n";
    }
    return 0;
  }
  if (!repository.empty()) {
    absl::StatusOr<int64_t> version = mugl::PublishCheckpointVersion(
        summary->last_checkpoint, repository, model);
    if (!version.ok()) {
      std::cerr << "mugl-train: cannot add the checkpoint to " << repository
                << ": " << version.status().message() << "\n";
      return 1;
    }
    std::cerr << "mugl-train: added as version " << *version << " of model "
              << model << " in " << repository << " (" << repository << "/"
              << model << "/" << *version << "/)\n";
  }
  return 0;
}
