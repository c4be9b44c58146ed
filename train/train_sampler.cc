#include "train/train_sampler.h"

#include <algorithm>
#include <map>

#include "model/counter_rng.h"

namespace mugl {
namespace {

constexpr uint64_t kSamplerSalt = 0x5a3c1e0f2b4d6987ull;

template <typename T>
void Shuffle(std::vector<T>* v, CounterRng* rng) {
  for (size_t i = v->size(); i > 1; --i) {
    std::swap((*v)[i - 1], (*v)[rng->UniformInt(static_cast<uint32_t>(i))]);
  }
}

}  // namespace

std::vector<int64_t> EpochOrder(const std::vector<int>& labels, Balance balance,
                                uint64_t seed, int epoch) {
  CounterRng rng(seed ^ kSamplerSalt, static_cast<uint64_t>(epoch));
  std::vector<int64_t> order;
  if (balance == Balance::kNone) {
    order.resize(labels.size());
    for (size_t i = 0; i < labels.size(); ++i) order[i] = i;
  } else {
    std::map<int, std::vector<int64_t>> by_class;
    for (size_t i = 0; i < labels.size(); ++i) by_class[labels[i]].push_back(i);
    size_t most = 0;
    for (const auto& [c, members] : by_class)
      most = std::max(most, members.size());
    for (auto& [c, members] : by_class) {
      for (size_t r = 0; r + members.size() <= most; r += members.size()) {
        order.insert(order.end(), members.begin(), members.end());
      }
      const size_t rest = most % members.size();
      if (rest > 0) {
        Shuffle(&members, &rng);
        order.insert(order.end(), members.begin(), members.begin() + rest);
      }
    }
  }
  Shuffle(&order, &rng);
  return order;
}

}  // namespace mugl
