// The requests of a load run, a pure function of the plan seed: request
// number n gets an explicit non-zero seed and (when no class is fixed) a
// class drawn from that seed, so any request can be repeated with
// mugl-sample or mugl-client (--class C --count N --seed S).
//
// Immutable after construction; thread-safe.
#ifndef MUGL_CLIENT_LOADGEN_REQUEST_PLAN_H_
#define MUGL_CLIENT_LOADGEN_REQUEST_PLAN_H_

#include <cstdint>

namespace mugl::loadgen {

struct PlannedRequest {
  int64_t number = 0;  // 0, 1, 2... in the order the run starts them
  uint64_t seed = 0;   // never 0
  int class_id = 0;
  int count = 1;
  int viewpoint = 0;
};

class RequestPlan {
 public:
  // fixed_class < 0: a random class in [0, num_classes) per request.
  RequestPlan(uint64_t plan_seed, int fixed_class, int num_classes, int count,
              int viewpoint);

  PlannedRequest Get(int64_t number) const;

 private:
  uint64_t plan_seed_;
  int fixed_class_;
  int num_classes_;
  int count_;
  int viewpoint_;
};

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_REQUEST_PLAN_H_
