// latent_probe: where a trained checkpoint's MMD gap to the published
// weights comes from (docs/training.md, "Where the gap is"). For each class,
// N training samples and the held-out samples are compared, as global joint
// positions (train/eval.h), four ways:
//   data       the N training motions themselves (no network): the floor
//              that a model reproducing its training set would reach;
//   posterior  the decoder on the encoder's posterior means of those N
//              motions, at generation's camera 0 (Generator::DecodeLatents);
//   sampled    the same with z drawn from each posterior, mean + sd * eps;
//              (also the mean KL term at those z, nats a sample);
//   prior      generation as mugl-eval runs it (z from the mixture prior,
//              seed 2024, camera 0).
// If `posterior` is near `data` while `prior` is far, the decoder has learnt
// the motions and the gap is in the latents generation draws; if
// `posterior` is far too, the decoder itself is short.
//
// Usage: latent_probe --checkpoint C --train-data D --held-out H
//        [--per-class 60] [--threads 2]
// A probe for experiments, not a test; prints one table.
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/mugl_net.h"
#include "train/dataset.h"
#include "train/eval.h"
#include "train/loss.h"
#include "train/mmd.h"

namespace mugl {
namespace {

constexpr int kT = 64, kJ = 24;

struct GroupSums {
  double a[2] = {0, 0}, s[2] = {0, 0};
  int n[2] = {0, 0};
};

int Run(int argc, char** argv) {
  std::string checkpoint_path, train_path, held_out_path;
  int per_class = 60, threads = 2;
  CLI::App app{"Where a checkpoint's MMD gap comes from (docs/training.md)"};
  app.add_option("--checkpoint", checkpoint_path)->required();
  app.add_option("--train-data", train_path)->required();
  app.add_option("--held-out", held_out_path)->required();
  app.add_option("--per-class", per_class);
  app.add_option("--threads", threads);
  CLI11_PARSE(app, argc, argv);
  torch::set_num_threads(threads);

  auto checkpoint = ReadCheckpoint(checkpoint_path);
  auto generator = Generator::Load(checkpoint_path);
  auto train = ReadMotionDataset(train_path);
  auto held = ReadMotionDataset(held_out_path);
  for (const absl::Status& s : {checkpoint.status(), generator.status(),
                                train.status(), held.status()}) {
    if (!s.ok()) {
      std::fprintf(stderr, "latent_probe: %s\n", s.ToString().c_str());
      return 1;
    }
  }
  MuglNet net;
  if (absl::Status s = net->LoadStateDict(checkpoint->weights); !s.ok()) {
    std::fprintf(stderr, "latent_probe: %s\n", s.ToString().c_str());
    return 1;
  }
  net->eval();
  torch::NoGradGuard no_grad;
  const Manifest& manifest = (*generator)->manifest();

  std::map<int, std::vector<int64_t>> train_by_class, held_by_class;
  for (int64_t i = 0; i < train->size; ++i) {
    auto& v = train_by_class[train->labels[i]];
    if (static_cast<int>(v.size()) < per_class) v.push_back(i);
  }
  for (int64_t i = 0; i < held->size; ++i) {
    held_by_class[held->labels[i]].push_back(i);
  }
  const std::vector<double> bandwidths = PublishedBandwidths();
  const char* kinds[] = {"data", "posterior", "sampled", "prior"};
  GroupSums sums[4];
  double kl_sum[2] = {0, 0};
  at::Generator noise_rng = at::make_generator<at::CPUGeneratorImpl>(7);
  OutputOptions output;
  output.include_rotations = false;

  for (const auto& [c, members] : train_by_class) {
    const auto held_it = held_by_class.find(c);
    if (held_it == held_by_class.end()) continue;
    const int people = manifest.class_num_people[c];
    const int dim = people * kJ * 3;
    const int n = static_cast<int>(members.size());
    const int m = static_cast<int>(held_it->second.size());
    std::vector<float> real;
    for (int64_t i : held_it->second) DatasetPositions(*held, i, people, &real);

    // The encoder's inputs, as the trainer builds them.
    std::vector<float> x, root, seq;
    for (int64_t i : members) {
      const size_t s = static_cast<size_t>(i);
      x.insert(x.end(), train->rot6d.begin() + s * kT * 288,
               train->rot6d.begin() + (s + 1) * kT * 288);
      for (int t = 0; t < kT; ++t) {
        const float* r = train->root.data() + (s * kT + t) * 6;
        for (int a = 0; a < 3; ++a) root.push_back(r[a]);
        for (int a = 0; a < 3; ++a) root.push_back(r[3 + a] - r[a]);
      }
      seq.insert(seq.end(), train->seq.begin() + s * kT,
                 train->seq.begin() + (s + 1) * kT);
    }
    torch::Tensor tx = torch::from_blob(x.data(), {n, kT, 288}).clone();
    torch::Tensor troot = torch::from_blob(root.data(), {n, kT, 6}).clone();
    torch::Tensor tseq = torch::from_blob(seq.data(), {n, kT, 1}).clone();
    torch::Tensor y =
        torch::one_hot(torch::full({n}, c, torch::kInt64), NetDims::kClasses)
            .to(torch::kFloat32);
    torch::Tensor v = tx.select(1, 0).slice(1, 0, 6).contiguous();
    EncoderOutput enc = net->Encode(tx, y, v, troot, tseq);
    torch::Tensor sampled =
        enc.mean + enc.variance.sqrt() * torch::randn(enc.mean.sizes(),
                                                      noise_rng,
                                                      torch::kFloat32);

    // The KL term (one-sample estimate at the sampled z), nats a sample.
    const double kl = MixtureKl(sampled, enc.mean, enc.variance,
                                net->PriorMeans(), net->PriorVariances())
                          .item<double>();
    kl_sum[people - 1] += kl;

    std::vector<std::vector<float>> sets(4);
    for (int64_t i : members) DatasetPositions(*train, i, people, &sets[0]);
    const std::vector<int> class_ids(n, c);
    for (int k = 1; k <= 2; ++k) {
      torch::Tensor z = (k == 1 ? enc.mean : sampled).contiguous();
      auto motions = (*generator)
                         ->DecodeLatents(absl::Span<const float>(
                                             z.data_ptr<float>(), z.numel()),
                                         class_ids, 0, output);
      if (!motions.ok()) {
        std::fprintf(stderr, "latent_probe: %s\n",
                     motions.status().ToString().c_str());
        return 1;
      }
      for (const Motion& motion : *motions) MotionPositions(motion, &sets[k]);
    }
    auto prior = (*generator)->GenerateRequest(c, 2024, n, 0, output);
    if (!prior.ok()) {
      std::fprintf(stderr, "latent_probe: %s\n",
                   prior.status().ToString().c_str());
      return 1;
    }
    for (const Motion& motion : *prior) MotionPositions(motion, &sets[3]);

    std::printf("class %3d (%d)", c, people);
    for (int k = 0; k < 4; ++k) {
      auto a = MmdA(sets[k], n, real, m, kT, dim, bandwidths);
      auto s = MmdS(sets[k], n, real, m, kT, dim, bandwidths);
      if (!a.ok() || !s.ok()) {
        std::fprintf(stderr, "latent_probe: class %d: %s\n", c,
                     (a.ok() ? s.status() : a.status()).ToString().c_str());
        return 1;
      }
      GroupSums& g = sums[k];
      g.a[people - 1] += a->value;
      g.s[people - 1] += s->value;
      g.n[people - 1] += 1;
      std::printf("  %s %.4f", kinds[k], a->value);
    }
    std::printf("\n");
  }
  std::printf("\n%-10s %-22s %-22s\n", "", "one-person MMD-A MMD-S",
              "two-person MMD-A MMD-S");
  for (int k = 0; k < 4; ++k) {
    const GroupSums& g = sums[k];
    std::printf("%-10s %10.4f %10.4f  %10.4f %10.4f\n", kinds[k],
                g.a[0] / std::max(1, g.n[0]), g.s[0] / std::max(1, g.n[0]),
                g.a[1] / std::max(1, g.n[1]), g.s[1] / std::max(1, g.n[1]));
  }
  std::printf("%-10s %10.2f %21.2f\n", "KL (nats)",
              kl_sum[0] / std::max(1, sums[0].n[0]),
              kl_sum[1] / std::max(1, sums[0].n[1]));
  return 0;
}

}  // namespace
}  // namespace mugl

int main(int argc, char** argv) { return mugl::Run(argc, argv); }
