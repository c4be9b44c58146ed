#include "client/loadgen/request_plan.h"

#include <algorithm>

namespace mugl::loadgen {
namespace {

// SplitMix64's finaliser: a bijection of 64-bit values with good mixing.
uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace

RequestPlan::RequestPlan(uint64_t plan_seed, int fixed_class, int num_classes,
                         int count, int viewpoint)
    : plan_seed_(plan_seed),
      fixed_class_(fixed_class),
      num_classes_(std::max(num_classes, 1)),
      count_(count),
      viewpoint_(viewpoint) {}

PlannedRequest RequestPlan::Get(int64_t number) const {
  PlannedRequest request;
  request.number = number;
  const uint64_t mixed = Mix(Mix(plan_seed_) ^ static_cast<uint64_t>(number));
  // Seeds stay below 2^53 so that they survive JSON readers that use
  // doubles.
  request.seed = (mixed >> 11) | 1;
  request.class_id =
      fixed_class_ >= 0
          ? fixed_class_
          : static_cast<int>(Mix(mixed) % static_cast<uint64_t>(num_classes_));
  request.count = count_;
  request.viewpoint = viewpoint_;
  return request;
}

}  // namespace mugl::loadgen
