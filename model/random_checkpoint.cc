#include "model/random_checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>

#include <cmath>
#include <map>

#include "absl/strings/str_format.h"
#include "model/importer.h"
#include "model/mugl_net.h"
#include "model/torch_guard.h"

namespace mugl {

Manifest SyntheticManifest(const std::string& model_version) {
  Manifest m;
  m.model_version = model_version;
  m.sizes = ArchitectureSizes{NetDims::kClasses, NetDims::kPeople,
                              NetDims::kJoints,  NetDims::kFrames,
                              NetDims::kLatent,  NetDims::kComponents};
  for (int c = 0; c < NetDims::kClasses; ++c) {
    m.class_names.push_back(absl::StrFormat("class_%03d", c));
    const bool two = c == 19 || (c >= 49 && c <= 55) || (c >= 57 && c <= 59) ||
                     (c >= 105 && c <= 119);
    m.class_num_people.push_back(two ? 2 : 1);
  }
  m.parents = {-1, 0, 0, 0,  1,  2,  3,  4,  5,  6,  7,  8,
               9,  9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15};
  // Each joint 10 cm from its parent, fanned out so no bone is degenerate.
  m.rest_pose.assign(NetDims::kJoints * 3, 0.0f);
  for (int j = 1; j < NetDims::kJoints; ++j) {
    const int p = m.parents[j];
    m.rest_pose[j * 3 + 0] = m.rest_pose[p * 3 + 0] + 0.02f * ((j % 5) - 2);
    m.rest_pose[j * 3 + 1] = m.rest_pose[p * 3 + 1] + 0.09f;
    m.rest_pose[j * 3 + 2] = m.rest_pose[p * 3 + 2] + 0.01f * ((j % 3) - 1);
  }
  // The identity rotation in 6-D, and two turned cameras.
  m.viewpoints = {1,      0, 0, 1,      0,    0,     0.866f, -0.5f, 0.5f,
                  0.866f, 0, 0, 0.866f, 0.5f, -0.5f, 0.866f, 0,     0};
  m.length_threshold = 0.975f;
  m.fps = 7.5f;
  m.provenance.kind = "random";
  return m;
}

absl::StatusOr<Checkpoint> MakeRandomCheckpoint(const Manifest& manifest,
                                                uint64_t seed) {
  return RunTorchGuarded(
      "making a random checkpoint", [&]() -> absl::StatusOr<Checkpoint> {
        // LibTorch's default initialisation (uniform within 1/sqrt(fan_in)
        // for convolution and Linear weights and biases; BatchNorm at
        // identity; z_pre standard normal), drawn from a local generator.
        at::Generator generator =
            at::make_generator<at::CPUGeneratorImpl>(seed);
        torch::NoGradGuard no_grad;
        MuglNet net;
        std::map<std::string, int64_t> fan_in;
        for (auto& item : net->named_parameters()) {
          const torch::Tensor& t = item.value();
          const std::string& name = item.key();
          if (t.dim() >= 2 && name.size() > 7 &&
              name.compare(name.size() - 7, 7, ".weight") == 0) {
            fan_in[name.substr(0, name.size() - 7)] = t.numel() / t.size(0);
          }
        }
        for (auto& item : net->named_parameters()) {
          torch::Tensor t = item.value();
          const std::string& name = item.key();
          if (name == "z_pre") {
            t.normal_(0.0, 1.0, generator);
            continue;
          }
          if (name == "pi") continue;
          const std::string owner = name.substr(0, name.rfind('.'));
          auto it = fan_in.find(owner);
          if (it == fan_in.end()) continue;  // BatchNorm: stays at identity
          const double bound = 1.0 / std::sqrt(static_cast<double>(it->second));
          t.uniform_(-bound, bound, generator);
        }
        Checkpoint checkpoint;
        checkpoint.manifest = manifest;
        if (checkpoint.manifest.provenance.kind.empty()) {
          checkpoint.manifest.provenance.kind = "random";
        }
        checkpoint.manifest.provenance.details["init_seed"] = seed;
        checkpoint.weights = net->ExportStateDict();
        return checkpoint;
      });
}

}  // namespace mugl
