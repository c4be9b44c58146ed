#include "train/train_adam.h"

#include <cmath>
#include <map>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"

namespace mugl {

AdamOptimizer::AdamOptimizer(
    std::vector<std::pair<std::string, torch::Tensor>> params,
    AdamConfig config)
    : params_(std::move(params)), config_(config) {
  for (const auto& [name, p] : params_) {
    exp_avg_.push_back(torch::zeros_like(p));
    exp_avg_sq_.push_back(torch::zeros_like(p));
  }
}

void AdamOptimizer::ZeroGrad() {
  for (auto& [name, p] : params_) {
    if (p.grad().defined()) p.mutable_grad().zero_();
  }
}

void AdamOptimizer::Step(double lr) {
  torch::NoGradGuard no_grad;
  ++steps_;
  const double bias1 = 1.0 - std::pow(config_.beta1, steps_);
  const double bias2 = 1.0 - std::pow(config_.beta2, steps_);
  const double step_size = lr / bias1;
  const double bias2_sqrt = std::sqrt(bias2);
  for (size_t i = 0; i < params_.size(); ++i) {
    torch::Tensor& p = params_[i].second;
    if (!p.grad().defined()) continue;
    torch::Tensor grad = p.grad();
    if (config_.weight_decay != 0) grad = grad.add(p, config_.weight_decay);
    exp_avg_[i].mul_(config_.beta1).add_(grad, 1.0 - config_.beta1);
    exp_avg_sq_[i]
        .mul_(config_.beta2)
        .addcmul_(grad, grad, 1.0 - config_.beta2);
    torch::Tensor denom =
        (exp_avg_sq_[i].sqrt() / bias2_sqrt).add_(config_.eps);
    p.addcdiv_(exp_avg_[i], denom, -step_size);
  }
}

StateDict AdamOptimizer::ExportState() const {
  StateDict out;
  out.emplace_back("adam.step", torch::full({1}, steps_, torch::kInt64));
  for (size_t i = 0; i < params_.size(); ++i) {
    out.emplace_back(absl::StrCat("adam.", params_[i].first, ".exp_avg"),
                     exp_avg_[i].clone());
    out.emplace_back(absl::StrCat("adam.", params_[i].first, ".exp_avg_sq"),
                     exp_avg_sq_[i].clone());
  }
  return out;
}

absl::Status AdamOptimizer::ImportState(const StateDict& state) {
  std::map<std::string, torch::Tensor> by_name(state.begin(), state.end());
  auto find = [&](const std::string& name,
                  const torch::Tensor& like) -> absl::StatusOr<torch::Tensor> {
    auto it = by_name.find(name);
    if (it == by_name.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("optimizer state lacks '", name, "'"));
    }
    if (it->second.sizes() != like.sizes()) {
      return absl::InvalidArgumentError(
          absl::StrCat("optimizer state '", name, "' has the wrong shape"));
    }
    return it->second;
  };
  auto step = by_name.find("adam.step");
  if (step == by_name.end() || step->second.numel() != 1) {
    return absl::InvalidArgumentError("optimizer state lacks 'adam.step'");
  }
  std::vector<torch::Tensor> avg, avg_sq;
  for (size_t i = 0; i < params_.size(); ++i) {
    const std::string& name = params_[i].first;
    absl::StatusOr<torch::Tensor> a =
        find(absl::StrCat("adam.", name, ".exp_avg"), params_[i].second);
    if (!a.ok()) return a.status();
    absl::StatusOr<torch::Tensor> b =
        find(absl::StrCat("adam.", name, ".exp_avg_sq"), params_[i].second);
    if (!b.ok()) return b.status();
    avg.push_back(a->to(torch::kFloat32).clone());
    avg_sq.push_back(b->to(torch::kFloat32).clone());
  }
  exp_avg_ = std::move(avg);
  exp_avg_sq_ = std::move(avg_sq);
  steps_ = step->second.to(torch::kInt64).item<int64_t>();
  return absl::OkStatus();
}

}  // namespace mugl
