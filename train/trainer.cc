#include "train/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <sys/stat.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <stdexcept>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "model/checkpoint.h"
#include "model/mugl_net.h"
#include "model/random_checkpoint.h"
#include "model/torch_guard.h"
#include "motion/sha256.h"
#include "motion/status_macros.h"
#include "train/batch_norm_statistics.h"
#include "train/dataset.h"
#include "train/distributed.h"
#include "train/loss.h"
#include "train/rank_agreement.h"
#include "train/train_adam.h"
#include "train/train_forward.h"
#include "train/train_sampler.h"
#include "train/train_schedule.h"

extern "C" void openblas_set_num_threads(int num_threads);

namespace mugl {
namespace {

constexpr int kT = DatasetDims::kFrames;
constexpr int64_t kPrecomputeChunk = 256;

using Clock = std::chrono::steady_clock;

std::string NowUtc() {
  std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

// SplitMix64 of (seed, counter): the noise of one step.
uint64_t MixSeed(uint64_t seed, uint64_t counter) {
  uint64_t x = seed + 0x9e3779b97f4a7c15ull * (counter + 1);
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

nlohmann::json LossJson(const LossValues& v) {
  return {{"loss", v.total}, {"l3d", v.l3d},   {"l6d", v.l6d}, {"leg", v.leg},
          {"kl", v.kl},      {"root", v.root}, {"seq", v.seq}};
}

LossValues LossFromJson(const nlohmann::json& j) {
  LossValues v;
  v.total = j.value("loss", 0.0);
  v.l3d = j.value("l3d", 0.0);
  v.l6d = j.value("l6d", 0.0);
  v.leg = j.value("leg", 0.0);
  v.kl = j.value("kl", 0.0);
  v.root = j.value("root", 0.0);
  v.seq = j.value("seq", 0.0);
  return v;
}

void AddScaled(const LossValues& v, double scale, LossValues* sum) {
  sum->total += v.total * scale;
  sum->l3d += v.l3d * scale;
  sum->l6d += v.l6d * scale;
  sum->leg += v.leg * scale;
  sum->kl += v.kl * scale;
  sum->root += v.root * scale;
  sum->seq += v.seq * scale;
}

absl::Status EnsureDir(const std::string& path) {
  struct stat info;
  if (stat(path.c_str(), &info) == 0) {
    if (S_ISDIR(info.st_mode)) return absl::OkStatus();
    return absl::InvalidArgumentError(
        absl::StrCat("--out-dir ", path, " is not a directory"));
  }
  if (mkdir(path.c_str(), 0755) != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot create --out-dir ", path));
  }
  return absl::OkStatus();
}

torch::Tensor FromVector(std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(v.data(), shape, torch::kFloat32);
}

// The synchronised BatchNorm's all-reduce over a ProcessGroup; a failure
// is thrown (and caught by the training step's RunTorchGuarded).
class GroupBatchNormSync : public BatchNormSync {
 public:
  explicit GroupBatchNormSync(ProcessGroup* group) : group_(group) {}
  void AllReduceSum(torch::Tensor& t) override {
    absl::Status s = group_->AllReduceSum(t, "the BatchNorm all-reduce");
    if (!s.ok()) throw std::runtime_error(std::string(s.message()));
  }

 private:
  ProcessGroup* group_;
};

// A file's size and modification time, to notice that it changed.
struct FileStamp {
  int64_t size = -1;
  int64_t mtime_ns = -1;
  bool operator==(const FileStamp& o) const {
    return size == o.size && mtime_ns == o.mtime_ns;
  }
};

FileStamp StampOf(const std::string& path) {
  struct stat info;
  FileStamp stamp;
  if (stat(path.c_str(), &info) == 0) {
    stamp.size = info.st_size;
    stamp.mtime_ns = static_cast<int64_t>(info.st_mtim.tv_sec) * 1000000000 +
                     info.st_mtim.tv_nsec;
  }
  return stamp;
}

// The command-line flag of a TrainOptions JSON key.
std::string FlagOf(const std::string& key) {
  if (key == "data_path") return "--data";
  if (key == "kl_stop") return "--kl-max";
  std::string flag = "--" + key;
  for (char& c : flag) {
    if (c == '_') c = '-';
  }
  return flag;
}

}  // namespace

std::string TrainStatePath(const std::string& checkpoint_path) {
  return checkpoint_path + ".state";
}

struct Trainer::Impl {
  TrainOptions options;
  MotionDataset data;
  std::string data_sha256;
  FileStamp data_stamp;
  std::vector<float> root_target;  // N x 64 x 6
  std::vector<float> positions;    // N x 64 x 144
  torch::Tensor t_rot6d, t_mask, t_labels, t_root, t_seq, t_mean_pose,
      t_positions;
  Manifest manifest;
  MuglNet net;
  std::unique_ptr<AdamOptimizer> adam;
  LossWeights weights;
  nlohmann::json init_info = nlohmann::json::object();
  // Data-parallel: the group (null: one process), this rank, the ranks.
  ProcessGroup* group = nullptr;
  int rank = 0;
  int world = 1;
  std::unique_ptr<GroupBatchNormSync> bn_sync;
  std::string resume_sha256;  // the checkpoint resumed from, if any

  // The run's position: the next step to take.
  int epoch = 0;
  int64_t step = 0;
  int64_t global_step = 0;
  LossValues sums;  // this epoch so far, weighted by batch size
  int64_t samples_in_epoch = 0;

  absl::Status PrepareData();
  absl::Status Initialise();
  absl::Status RestoreFrom(const std::string& path);
  // --average-checkpoints: every trained parameter becomes the mean of its
  // value (the init checkpoint's) and the listed checkpoints'; returns
  // their paths and checksums for the provenance.
  absl::StatusOr<nlohmann::json> AverageCheckpoints();
  absl::StatusOr<std::string> Save(const std::string& name);
  // Checks the data file, then saves (rank 0 writes), agreed by all ranks.
  absl::StatusOr<std::string> SaveChecked(const std::string& name);
  // Error if the data file changed since it was read (size or mtime, then
  // the hash); agreed by all ranks.
  absl::Status CheckDataUnchanged();
  // The forward pass of this rank's shard of the global batch [begin,
  // begin + count) of `order`, with the reparameterisation noise of global
  // step `noise_step`. Throws (c10::Error, a failed all-reduce).
  struct BatchForward {
    LossTargets targets;
    torch::Tensor kl;
    DecoderOutput dec;
  };
  // With prior_latent, z is drawn from the mixture prior (a uniform
  // component, as the generator draws it) instead of the encoder's
  // posterior; the targets and the encoder's forward are the same.
  BatchForward ForwardBatch(const std::vector<int64_t>& order, int64_t begin,
                            int64_t count, int64_t noise_step,
                            bool prior_latent = false);
  absl::StatusOr<LossValues> TrainStep(const std::vector<int64_t>& order,
                                       int64_t begin, int64_t count, double lr,
                                       double kl_weight);
  // --precise-bn-batches: the BatchNorm statistics from that many full
  // batches of the epoch after the last (batch_norm_statistics.h).
  absl::Status PreciseBatchNorm(Balance balance);
  // Data-parallel start: every rank's options and inputs agree, then rank
  // 0's parameters and buffers everywhere.
  absl::Status AgreeAtStart();
  // Everything of Create on this rank alone.
  absl::Status Setup(const TrainOptions& options, ProcessGroup* group);
  // The sum over ranks of every parameter's gradient, in one buffer.
  absl::Status AllReduceGradients();
  std::string VersionString() const {
    return absl::StrCat(options.model_version, "-e", epoch, "-s", global_step);
  }
};

Trainer::Trainer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Trainer::~Trainer() = default;
const TrainOptions& Trainer::options() const { return impl_->options; }
int64_t Trainer::data_size() const { return impl_->data.size; }

absl::Status Trainer::Impl::PrepareData() {
  MUGL_ASSIGN_OR_RETURN(data, ReadMotionDataset(options.data_path));
  if (data.size < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(options.data_path, ": no samples"));
  }
  data_stamp = StampOf(options.data_path);
  MUGL_ASSIGN_OR_RETURN(data_sha256, Sha256FileHex(options.data_path));
  const int64_t n = data.size;
  // The encoder's and the loss's root targets: person 1's root, and person
  // 2's displacement from it.
  root_target.resize(static_cast<size_t>(n) * kT * 6);
  for (size_t i = 0; i < root_target.size() / 6; ++i) {
    const float* r = data.root.data() + i * 6;
    float* out = root_target.data() + i * 6;
    for (int a = 0; a < 3; ++a) {
      out[a] = r[a];
      out[3 + a] = r[3 + a] - r[a];
    }
  }
  positions.resize(static_cast<size_t>(n) * kT * 144);
  std::vector<int64_t> labels(data.labels.begin(), data.labels.end());
  return RunTorchGuarded("preparing the training data", [&]() {
    t_rot6d = FromVector(data.rot6d, {n, kT, 288});
    t_mask = FromVector(data.mask, {n, kT, 144});
    t_root = FromVector(root_target, {n, kT, 6});
    t_seq = FromVector(data.seq, {n, kT, 1});
    t_mean_pose = FromVector(data.mean_pose, {n, 144});
    t_positions = FromVector(positions, {n, kT, 144});
    t_labels = torch::tensor(labels, torch::kInt64);
    // The 3-D targets are fixed: forward kinematics of the data, once.
    torch::NoGradGuard no_grad;
    for (int64_t b = 0; b < n; b += kPrecomputeChunk) {
      const int64_t e = std::min(n, b + kPrecomputeChunk);
      t_positions.slice(0, b, e).copy_(PositionsFromRot6d(
          t_rot6d.slice(0, b, e), t_mean_pose.slice(0, b, e)));
    }
    return absl::OkStatus();
  });
}

absl::Status Trainer::Impl::Initialise() {
  // The manifest of the checkpoints this run writes.
  if (!options.manifest_from.empty()) {
    MUGL_ASSIGN_OR_RETURN(Checkpoint source,
                          ReadCheckpoint(options.manifest_from));
    manifest = source.manifest;
  }
  if (!options.init_checkpoint.empty()) {
    MUGL_ASSIGN_OR_RETURN(Checkpoint init,
                          ReadCheckpoint(options.init_checkpoint));
    if (options.manifest_from.empty()) manifest = init.manifest;
    MUGL_RETURN_IF_ERROR(net->LoadStateDict(init.weights));
    init_info = {{"init", "checkpoint"},
                 {"init_checkpoint", options.init_checkpoint},
                 {"init_checkpoint_sha256", ContentChecksum(init)},
                 {"init_model_version", init.manifest.model_version}};
    if (!options.average_checkpoints.empty()) {
      MUGL_ASSIGN_OR_RETURN(init_info["averaged_with"], AverageCheckpoints());
    }
  } else {
    if (options.manifest_from.empty()) {
      manifest = SyntheticManifest(options.model_version);
      manifest.rest_pose.assign(data.mean_pose.begin(),
                                data.mean_pose.begin() + 72);
    }
    MUGL_ASSIGN_OR_RETURN(Checkpoint random,
                          MakeRandomCheckpoint(manifest, options.seed));
    MUGL_RETURN_IF_ERROR(net->LoadStateDict(random.weights));
    MUGL_RETURN_IF_ERROR(RunTorchGuarded("scaling z_pre", [&]() {
      torch::NoGradGuard no_grad;
      net->z_pre.mul_(options.z_pre_scale);
      return absl::OkStatus();
    }));
    init_info = {{"init", "random"}, {"init_seed", options.seed}};
  }
  return absl::OkStatus();
}

absl::StatusOr<nlohmann::json> Trainer::Impl::AverageCheckpoints() {
  nlohmann::json sources = nlohmann::json::array();
  std::vector<Checkpoint> others;
  for (const std::string& path : options.average_checkpoints) {
    MUGL_ASSIGN_OR_RETURN(Checkpoint c, ReadCheckpoint(path));
    sources.push_back({{"checkpoint", path},
                       {"checkpoint_sha256", ContentChecksum(c)},
                       {"model_version", c.manifest.model_version}});
    others.push_back(std::move(c));
  }
  MUGL_RETURN_IF_ERROR(RunTorchGuarded("averaging checkpoints", [&]() {
    torch::NoGradGuard no_grad;
    for (auto& item : net->named_parameters()) {
      torch::Tensor sum = item.value().to(torch::kFloat64);
      for (size_t i = 0; i < others.size(); ++i) {
        const auto it =
            std::find_if(others[i].weights.begin(), others[i].weights.end(),
                         [&](const auto& w) { return w.first == item.key(); });
        if (it == others[i].weights.end() ||
            it->second.sizes() != item.value().sizes()) {
          return absl::InvalidArgumentError(absl::StrCat(
              "--average-checkpoints: ", options.average_checkpoints[i],
              it == others[i].weights.end() ? " lacks parameter '"
                                            : " has another shape of '",
              item.key(), "'"));
        }
        sum += it->second.to(torch::kFloat64);
      }
      item.value().copy_(sum / static_cast<double>(others.size() + 1));
    }
    return absl::OkStatus();
  }));
  return sources;
}

absl::Status Trainer::Impl::RestoreFrom(const std::string& path) {
  MUGL_ASSIGN_OR_RETURN(Checkpoint main, ReadCheckpoint(path));
  MUGL_ASSIGN_OR_RETURN(Checkpoint state, ReadCheckpoint(TrainStatePath(path)));
  const nlohmann::json& details = state.manifest.provenance.details;
  if (!details.contains("trainer_state")) {
    return absl::InvalidArgumentError(
        absl::StrCat(TrainStatePath(path), ": not a training state file"));
  }
  const nlohmann::json& s = details["trainer_state"];
  if (s.value("checkpoint_sha256", "") != ContentChecksum(main)) {
    return absl::InvalidArgumentError(absl::StrCat(
        TrainStatePath(path), " belongs to another checkpoint than ", path));
  }
  if (s.value("data_sha256", "") != data_sha256) {
    return absl::InvalidArgumentError(
        absl::StrCat("--resume: ", options.data_path,
                     " is not the data file the run was trained on"));
  }
  manifest = main.manifest;
  resume_sha256 = ContentChecksum(main);
  MUGL_RETURN_IF_ERROR(net->LoadStateDict(main.weights));
  MUGL_RETURN_IF_ERROR(adam->ImportState(state.weights));
  epoch = s.at("epoch").get<int>();
  step = s.at("step").get<int64_t>();
  global_step = s.at("global_step").get<int64_t>();
  sums = LossFromJson(s.at("sums"));
  samples_in_epoch = s.at("samples_in_epoch").get<int64_t>();
  if (s.contains("init_info")) init_info = s["init_info"];
  return absl::OkStatus();
}

absl::StatusOr<std::string> Trainer::Impl::Save(const std::string& name) {
  const std::string path = absl::StrCat(options.out_dir, "/", name);
  if (rank != 0) return path;  // only rank 0 writes
  Checkpoint c;
  c.manifest = manifest;
  c.manifest.model_version = VersionString();
  Provenance& p = c.manifest.provenance;
  p.kind = "trained";
  p.source_file = options.data_path;
  p.source_sha256 = data_sha256;
  p.created_utc = NowUtc();
  p.details = {{"options", TrainOptionsToJson(options)},
               {"epoch", epoch},
               {"step", step},
               {"global_step", global_step},
               {"data_samples", data.size},
               {"threads", options.threads},
               {"world_size", world}};
  p.details.update(init_info);
  MUGL_RETURN_IF_ERROR(RunTorchGuarded("exporting the weights", [&]() {
    c.weights = net->ExportStateDict();
    return absl::OkStatus();
  }));
  MUGL_RETURN_IF_ERROR(WriteCheckpoint(path, c));

  Checkpoint state;
  state.manifest = c.manifest;
  state.manifest.provenance.details["trainer_state"] = {
      {"checkpoint_sha256", ContentChecksum(c)},
      {"data_sha256", data_sha256},
      {"epoch", epoch},
      {"step", step},
      {"global_step", global_step},
      {"sums", LossJson(sums)},
      {"samples_in_epoch", samples_in_epoch},
      {"init_info", init_info},
      {"options", TrainOptionsToJson(options)}};
  MUGL_RETURN_IF_ERROR(RunTorchGuarded("exporting the optimizer state", [&]() {
    state.weights = adam->ExportState();
    return absl::OkStatus();
  }));
  MUGL_RETURN_IF_ERROR(WriteCheckpoint(TrainStatePath(path), state));
  return path;
}

Trainer::Impl::BatchForward Trainer::Impl::ForwardBatch(
    const std::vector<int64_t>& order, int64_t begin, int64_t count,
    int64_t noise_step, bool prior_latent) {
  // This rank's shard of the global batch [begin, begin + count).
  const int64_t lo = count * rank / world, hi = count * (rank + 1) / world;
  torch::Tensor index =
      torch::from_blob(const_cast<int64_t*>(order.data() + begin + lo),
                       {hi - lo}, torch::kInt64)
          .clone();
  BatchForward f;
  LossTargets& t = f.targets;
  t.rot6d = t_rot6d.index_select(0, index);
  t.mask = t_mask.index_select(0, index);
  t.labels = t_labels.index_select(0, index);
  t.root = t_root.index_select(0, index);
  t.seq = t_seq.index_select(0, index);
  t.mean_pose = t_mean_pose.index_select(0, index);
  t.positions = t_positions.index_select(0, index);
  torch::Tensor y =
      torch::one_hot(t.labels, NetDims::kClasses).to(torch::kFloat32);
  // The viewpoint input: person 1's root rotation in the first frame.
  torch::Tensor v = t.rot6d.select(1, 0).slice(1, 0, 6).contiguous();

  const bool fast = options.forward == "fast";
  BatchNormSync* sync = bn_sync.get();
  EncoderOutput enc = fast
                          ? FastEncode(*net, t.rot6d, y, v, t.root, t.seq, sync)
                          : net->Encode(t.rot6d, y, v, t.root, t.seq);
  at::Generator generator = at::make_generator<at::CPUGeneratorImpl>(
      MixSeed(options.seed, static_cast<uint64_t>(noise_step)));
  // The global batch's noise; this rank's rows of it.
  torch::Tensor noise =
      group == nullptr
          ? torch::randn(enc.mean.sizes(), generator, torch::kFloat32)
          : torch::randn({count, enc.mean.size(1)}, generator, torch::kFloat32)
                .slice(0, lo, hi);
  torch::Tensor z = enc.mean + enc.variance.sqrt() * noise;
  if (prior_latent) {
    torch::Tensor means = net->PriorMeans(), variances = net->PriorVariances();
    torch::Tensor component =
        torch::randint(means.size(0), {count}, generator, torch::kInt64)
            .slice(0, lo, hi);
    z = means.index_select(0, component) +
        variances.index_select(0, component).sqrt() * noise;
  }
  f.kl = MixtureKl(z, enc.mean, enc.variance, net->PriorMeans(),
                   net->PriorVariances());
  f.dec = fast ? FastDecode(*net, z, y, v, sync) : net->Decode(z, y, v);
  return f;
}

absl::StatusOr<LossValues> Trainer::Impl::TrainStep(
    const std::vector<int64_t>& order, int64_t begin, int64_t count, double lr,
    double kl_weight) {
  BatchForward f = ForwardBatch(order, begin, count, global_step);
  const LossTargets& t = f.targets;
  const DecoderOutput& dec = f.dec;
  const torch::Tensor& kl = f.kl;
  LossTerms terms;
  if (group == nullptr) {
    terms = MuglLoss(dec.rot6d, dec.root, dec.seq, kl, t, weights, kl_weight);
  } else {
    // The global batch's denominators, then this rank's share of the loss.
    const LossDenominators local = LocalLossDenominators(t);
    torch::Tensor d = torch::tensor({local.mask_person1, local.mask_person2,
                                     local.mask_root, local.samples},
                                    torch::kFloat64);
    MUGL_RETURN_IF_ERROR(
        group->AllReduceSum(d, "the loss denominators' all-reduce"));
    LossDenominators global;
    global.mask_person1 = d[0].item<double>();
    global.mask_person2 = d[1].item<double>();
    global.mask_root = d[2].item<double>();
    global.samples = d[3].item<double>();
    terms = MuglLoss(dec.rot6d, dec.root, dec.seq, kl, t, weights, kl_weight,
                     &global);
  }
  adam->ZeroGrad();
  terms.total.backward();
  if (group != nullptr) MUGL_RETURN_IF_ERROR(AllReduceGradients());
  adam->Step(lr);
  LossValues v_out;
  v_out.total = terms.total.item<double>();
  v_out.l3d = terms.l3d.item<double>();
  v_out.l6d = terms.l6d.item<double>();
  v_out.leg = terms.leg.item<double>();
  v_out.kl = terms.kl.item<double>();
  v_out.root = terms.root.item<double>();
  v_out.seq = terms.seq.item<double>();
  return v_out;
}

absl::Status Trainer::Impl::PreciseBatchNorm(Balance balance) {
  const std::vector<int64_t> order =
      EpochOrder(data.labels, balance, options.seed, options.epochs);
  const int64_t total = static_cast<int64_t>(order.size());
  if (total == 0) return absl::OkStatus();
  const int64_t batch = std::min<int64_t>(options.batch_size, total);
  const int batches = static_cast<int>(
      std::min<int64_t>(options.precise_bn_batches, total / batch));
  return RunTorchGuarded("the BatchNorm statistics", [&]() -> absl::Status {
    net->train();
    torch::NoGradGuard no_grad;
    EstimateBatchNormStatistics(*net, batches, [&](int k) {
      ForwardBatch(order, k * batch, batch, global_step + k,
                   options.precise_bn_source == "prior");
    });
    return absl::OkStatus();
  });
}

absl::Status Trainer::Impl::AllReduceGradients() {
  std::vector<torch::Tensor> grads;
  for (const torch::Tensor& p : net->parameters(/*recurse=*/true)) {
    if (p.requires_grad() && p.grad().defined()) grads.push_back(p.grad());
  }
  if (grads.empty()) return absl::OkStatus();
  std::vector<torch::Tensor> flat;
  for (const torch::Tensor& g : grads) flat.push_back(g.reshape({-1}));
  torch::Tensor buffer = torch::cat(flat);
  MUGL_RETURN_IF_ERROR(group->AllReduceSum(buffer, "the gradient all-reduce"));
  int64_t offset = 0;
  for (torch::Tensor& g : grads) {
    const int64_t n = g.numel();
    g.copy_(buffer.slice(0, offset, offset + n).view(g.sizes()));
    offset += n;
  }
  return absl::OkStatus();
}

absl::Status Trainer::Impl::AgreeAtStart() {
  RankFacts facts;
  facts.emplace_back("WORLD_SIZE", absl::StrCat(world));
  const nlohmann::json o = TrainOptionsToJson(options);
  for (const auto& [key, value] : o.items()) {
    // Per rank: its threads, its paths (files are compared by content).
    if (key == "threads" || key == "out_dir" || key == "data_path" ||
        key == "init_checkpoint" || key == "manifest_from" || key == "resume") {
      continue;
    }
    facts.emplace_back(FlagOf(key), value.is_string() ? value.get<std::string>()
                                                      : value.dump());
  }
  facts.emplace_back("the data file (SHA-256, samples)",
                     absl::StrCat(data_sha256, ", ", data.size));
  std::string start;
  if (!options.resume.empty()) {
    start = absl::StrCat("--resume of checkpoint ", resume_sha256,
                         " at global step ", global_step);
  } else if (!options.init_checkpoint.empty()) {
    start = absl::StrCat("--init-checkpoint ",
                         init_info.value("init_checkpoint_sha256", ""));
  } else {
    start = absl::StrCat("random weights of seed ", options.seed);
  }
  facts.emplace_back("the starting point (checkpoint content)", start);
  facts.emplace_back(
      "the manifest (classes)",
      Sha256Hex(absl::StrJoin(manifest.class_names, "\n")).substr(0, 16));
  MUGL_RETURN_IF_ERROR(CheckRanksAgree(*group, facts));
  // Rank 0's parameters and buffers on every rank (equal anyway: the same
  // seed or checkpoint).
  for (torch::Tensor& p : net->parameters(/*recurse=*/true)) {
    torch::Tensor data = p.detach();
    MUGL_RETURN_IF_ERROR(
        group->Broadcast(data, 0, "the parameters' broadcast"));
  }
  for (torch::Tensor& b : net->buffers(/*recurse=*/true)) {
    torch::Tensor data = b.detach();
    MUGL_RETURN_IF_ERROR(group->Broadcast(data, 0, "the buffers' broadcast"));
  }
  return absl::OkStatus();
}

absl::Status Trainer::Impl::CheckDataUnchanged() {
  absl::Status mine = [&]() -> absl::Status {
    const FileStamp now = StampOf(options.data_path);
    if (now == data_stamp) return absl::OkStatus();
    if (now.size < 0) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the data file ", options.data_path,
          " disappeared during the run; nothing saved (resume from the last "
          "checkpoint with the original file)"));
    }
    absl::StatusOr<std::string> sha = Sha256FileHex(options.data_path);
    if (sha.ok() && *sha == data_sha256) {
      data_stamp = now;  // touched, not changed
      return absl::OkStatus();
    }
    return absl::FailedPreconditionError(absl::StrCat(
        "the data file ", options.data_path, " changed during the run (size ",
        data_stamp.size, " -> ", now.size,
        " bytes, SHA-256 differs); nothing saved (resume from the last "
        "checkpoint with the original file)"));
  }();
  if (group == nullptr) return mine;
  return AgreeOnStatus(*group, mine, "the data file check");
}

absl::StatusOr<std::string> Trainer::Impl::SaveChecked(
    const std::string& name) {
  MUGL_RETURN_IF_ERROR(CheckDataUnchanged());
  absl::StatusOr<std::string> path = Save(name);
  if (group == nullptr) return path;
  MUGL_RETURN_IF_ERROR(
      AgreeOnStatus(*group, path.status(), "saving a checkpoint"));
  return path;
}

absl::StatusOr<std::unique_ptr<Trainer>> Trainer::Create(
    const TrainOptions& options, ProcessGroup* group) {
  auto impl = std::make_unique<Impl>();
  absl::Status ready = impl->Setup(options, group);
  if (group != nullptr) {
    // One rank's failure is every rank's, before anything is written.
    MUGL_RETURN_IF_ERROR(AgreeOnStatus(*group, ready, "the start-up"));
    MUGL_RETURN_IF_ERROR(impl->AgreeAtStart());
  }
  MUGL_RETURN_IF_ERROR(ready);
  return std::unique_ptr<Trainer>(new Trainer(std::move(impl)));
}

absl::Status Trainer::Impl::Setup(const TrainOptions& o, ProcessGroup* g) {
  Impl* impl = this;
  const TrainOptions& options = o;
  impl->options = options;
  if (g != nullptr) {
    impl->group = g;
    impl->rank = g->rank();
    impl->world = g->world_size();
    impl->bn_sync = std::make_unique<GroupBatchNormSync>(g);
    if (options.forward != "fast") {
      return absl::InvalidArgumentError(
          "--forward modules: not supported with WORLD_SIZE > 1 (its "
          "BatchNorm modules would use each rank's own batch statistics); "
          "use --forward fast");
    }
    if (options.batch_size < impl->world) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--batch-size ", options.batch_size, " is smaller than WORLD_SIZE=",
          impl->world, " (it is the global batch, split over the ranks)"));
    }
  }
  MUGL_RETURN_IF_ERROR(ValidateTrainOptions(options));
  at::set_num_threads(options.threads);
  openblas_set_num_threads(options.threads);
  if (impl->rank == 0) MUGL_RETURN_IF_ERROR(EnsureDir(options.out_dir));
  MUGL_RETURN_IF_ERROR(impl->PrepareData());
  impl->weights.local = options.w_local;
  impl->weights.rot6d = options.w_6d;
  impl->weights.leg = options.w_leg;
  impl->weights.root = options.w_root;
  impl->weights.seq = options.w_seq;
  impl->weights.leg_classes = options.leg_classes;
  impl->weights.leg_joints = options.leg_joints;
  if (options.resume.empty()) MUGL_RETURN_IF_ERROR(impl->Initialise());
  MUGL_RETURN_IF_ERROR(RunTorchGuarded("setting up the optimizer", [&]() {
    impl->net->train();
    std::vector<std::pair<std::string, torch::Tensor>> params;
    for (auto& item : impl->net->named_parameters(/*recurse=*/true)) {
      if (options.freeze_prior && item.key() == "z_pre") continue;
      if (item.value().requires_grad()) {
        params.emplace_back(item.key(), item.value());
      }
    }
    AdamConfig config;
    config.beta1 = options.beta1;
    config.beta2 = options.beta2;
    config.eps = options.adam_eps;
    config.weight_decay = options.weight_decay;
    impl->adam = std::make_unique<AdamOptimizer>(std::move(params), config);
    return absl::OkStatus();
  }));
  if (!options.resume.empty()) {
    MUGL_RETURN_IF_ERROR(impl->RestoreFrom(options.resume));
  }
  if (g != nullptr) {
    // Every shard of every batch must hold a sample: the last batch of an
    // epoch (the same size in every epoch) has total % batch samples.
    const int64_t total = static_cast<int64_t>(
        EpochOrder(
            impl->data.labels,
            options.balance == "none" ? Balance::kNone : Balance::kOversample,
            options.seed, 0)
            .size());
    const int64_t last = total % options.batch_size;
    if (last != 0 && last < impl->world) {
      return absl::InvalidArgumentError(
          absl::StrCat("an epoch's last batch has ", last, " samples (", total,
                       " per epoch, --batch-size ", options.batch_size,
                       "), fewer than WORLD_SIZE=", impl->world,
                       ": choose a --batch-size that leaves none or at least ",
                       impl->world));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<TrainSummary> Trainer::Run(
    const std::atomic<bool>* stop,
    const std::function<void(const StepReport&)>& on_step) {
  Impl& m = *impl_;
  const TrainOptions& o = m.options;
  const Balance balance =
      o.balance == "none" ? Balance::kNone : Balance::kOversample;
  const KlSchedule kl_schedule{o.kl_start, o.kl_stop, o.kl_cycles, o.kl_ratio};
  const KlSchedule kl_early_schedule{o.kl_early_start, o.kl_early_max,
                                     o.kl_cycles, o.kl_ratio};
  LrSchedule lr_schedule{o.lr, o.lr_decay_after, o.lr_step, o.lr_gamma};
  const std::string log_path = absl::StrCat(o.out_dir, "/train.jsonl");
  std::ofstream log;  // rank 0's
  if (m.rank == 0) {
    log.open(log_path, std::ios::app);
    if (!log) {
      absl::Status s =
          absl::InternalError(absl::StrCat("cannot open ", log_path));
      if (m.group == nullptr) return s;
      MUGL_RETURN_IF_ERROR(AgreeOnStatus(*m.group, s, "opening the log"));
    }
  }
  if (m.group != nullptr) {
    MUGL_RETURN_IF_ERROR(
        AgreeOnStatus(*m.group, absl::OkStatus(), "opening the log"));
  }
  // Data-parallel: whether any rank asked to stop, all-reduced with each
  // step's losses (and once before the first step).
  bool group_stop = false, group_stop_known = false;
  auto local_stop = [&]() { return stop != nullptr && stop->load(); };
  TrainSummary summary;
  const Clock::time_point started = Clock::now();
  Clock::time_point epoch_started = started;
  int64_t steps_this_run = 0, samples_this_run = 0;

  auto stopped = [&]() -> absl::StatusOr<TrainSummary> {
    MUGL_ASSIGN_OR_RETURN(summary.last_checkpoint,
                          m.SaveChecked(absl::StrFormat(
                              "stopped-e%04d-s%06d.mugl", m.epoch, m.step)));
    summary.stopped_early = true;
    summary.epochs_done = m.epoch;
    summary.global_step = m.global_step;
    return summary;
  };

  while (m.epoch < o.epochs) {
    const std::vector<int64_t> order =
        EpochOrder(m.data.labels, balance, o.seed, m.epoch);
    const int64_t total = static_cast<int64_t>(order.size());
    const int64_t steps = (total + o.batch_size - 1) / o.batch_size;
    const std::vector<double> kl_weights = CyclicalKlWeights(
        static_cast<int>(steps),
        m.epoch < o.kl_early_epochs ? kl_early_schedule : kl_schedule);
    const double lr = LearningRate(m.epoch, lr_schedule);
    while (m.step < steps) {
      bool stop_now = local_stop();
      if (m.group != nullptr) {
        if (!group_stop_known) {
          torch::Tensor flag =
              torch::full({1}, stop_now ? 1.0 : 0.0, torch::kFloat64);
          MUGL_RETURN_IF_ERROR(
              m.group->AllReduceSum(flag, "the stop flag's all-reduce"));
          group_stop = flag.item<double>() > 0;
        }
        stop_now = group_stop;
        group_stop_known = false;
      }
      if (stop_now || (o.max_steps >= 0 && steps_this_run >= o.max_steps)) {
        summary.samples_per_second =
            samples_this_run /
            std::max(
                1e-9,
                std::chrono::duration<double>(Clock::now() - started).count());
        return stopped();
      }
      const int64_t begin = m.step * o.batch_size;
      const int64_t count = std::min<int64_t>(o.batch_size, total - begin);
      const double step_lr =
          lr * WarmupFactor(m.global_step, o.lr_warmup_steps);
      MUGL_ASSIGN_OR_RETURN(
          LossValues values,
          RunTorchGuarded("training step", [&]() -> absl::StatusOr<LossValues> {
            return m.TrainStep(order, begin, count, step_lr,
                               kl_weights[m.step]);
          }));
      if (m.group != nullptr) {
        // The global batch's losses (the sum of the ranks' shares) and
        // whether any rank asked to stop.
        torch::Tensor sum = torch::tensor(
            {values.total, values.l3d, values.l6d, values.leg, values.kl,
             values.root, values.seq, local_stop() ? 1.0 : 0.0},
            torch::kFloat64);
        MUGL_RETURN_IF_ERROR(
            m.group->AllReduceSum(sum, "the step's loss all-reduce"));
        values.total = sum[0].item<double>();
        values.l3d = sum[1].item<double>();
        values.l6d = sum[2].item<double>();
        values.leg = sum[3].item<double>();
        values.kl = sum[4].item<double>();
        values.root = sum[5].item<double>();
        values.seq = sum[6].item<double>();
        group_stop = sum[7].item<double>() > 0;
        group_stop_known = true;
      }
      if (!std::isfinite(values.total)) {
        return absl::InternalError(
            absl::StrCat("the loss is not finite at epoch ", m.epoch, " step ",
                         m.step, " (try a lower --lr)"));
      }
      AddScaled(values, static_cast<double>(count), &m.sums);
      m.samples_in_epoch += count;
      ++m.step;
      ++m.global_step;
      ++steps_this_run;
      samples_this_run += count;
      if (on_step) {
        const double elapsed =
            std::chrono::duration<double>(Clock::now() - started).count();
        StepReport r;
        r.epoch = m.epoch;
        r.epochs = o.epochs;
        r.step = m.step;
        r.steps_per_epoch = steps;
        r.global_step = m.global_step;
        r.lr = step_lr;
        r.kl_weight = kl_weights[m.step - 1];
        r.loss = values;
        r.samples_per_second = samples_this_run / std::max(1e-9, elapsed);
        const int64_t remaining =
            (steps - m.step) +
            static_cast<int64_t>(o.epochs - m.epoch - 1) * steps;
        r.eta_seconds = elapsed / steps_this_run * remaining;
        r.world_size = m.world;
        on_step(r);
      }
    }
    // The epoch is done: its means, one log line, maybe a checkpoint.
    MUGL_RETURN_IF_ERROR(m.CheckDataUnchanged());
    const double n =
        static_cast<double>(std::max<int64_t>(1, m.samples_in_epoch));
    LossValues mean;
    AddScaled(m.sums, 1.0 / n, &mean);
    const double seconds =
        std::chrono::duration<double>(Clock::now() - epoch_started).count();
    nlohmann::json line = LossJson(mean);
    line["epoch"] = m.epoch;
    line["epochs"] = o.epochs;
    line["steps"] = steps;
    line["global_step"] = m.global_step;
    line["samples"] = m.samples_in_epoch;
    line["lr"] = lr;
    line["seconds"] = seconds;
    line["samples_per_second"] = m.samples_in_epoch / std::max(1e-9, seconds);
    if (m.rank == 0) {
      log << line.dump() << "\n";
      log.flush();
    }
    summary.last_epoch = mean;
    ++m.epoch;
    m.step = 0;
    m.sums = LossValues();
    m.samples_in_epoch = 0;
    epoch_started = Clock::now();
    if (m.epoch < o.epochs && o.save_every > 0 && m.epoch % o.save_every == 0) {
      MUGL_ASSIGN_OR_RETURN(
          summary.last_checkpoint,
          m.SaveChecked(absl::StrFormat("epoch-%04d.mugl", m.epoch)));
    }
  }
  if (o.precise_bn_batches > 0) {
    MUGL_RETURN_IF_ERROR(m.PreciseBatchNorm(balance));
  }
  MUGL_ASSIGN_OR_RETURN(summary.last_checkpoint, m.SaveChecked("final.mugl"));
  summary.epochs_done = m.epoch;
  summary.global_step = m.global_step;
  summary.samples_per_second =
      samples_this_run /
      std::max(1e-9,
               std::chrono::duration<double>(Clock::now() - started).count());
  return summary;
}

absl::StatusOr<TrainOptions> ReadResumeOptions(const std::string& checkpoint) {
  MUGL_ASSIGN_OR_RETURN(Checkpoint state,
                        ReadCheckpoint(TrainStatePath(checkpoint)));
  const nlohmann::json& details = state.manifest.provenance.details;
  if (!details.contains("trainer_state") ||
      !details["trainer_state"].contains("options")) {
    return absl::InvalidArgumentError(
        absl::StrCat(TrainStatePath(checkpoint), ": no training state"));
  }
  MUGL_ASSIGN_OR_RETURN(
      TrainOptions options,
      TrainOptionsFromJson(details["trainer_state"]["options"]));
  options.resume = checkpoint;
  options.max_steps = -1;
  return options;
}

}  // namespace mugl
