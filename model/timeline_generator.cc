#include "model/timeline_generator.h"

#include <cstddef>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "motion/status_macros.h"

namespace mugl {

absl::StatusOr<std::vector<std::vector<Motion>>> GenerateTimelineCandidates(
    const Generator& generator, const std::vector<CandidateRequest>& plan,
    int viewpoint) {
  const OutputOptions options = TimelineCandidateOptions();
  std::vector<MotionSpec> specs;
  specs.reserve(static_cast<size_t>(TimelineMotionCost(plan)));
  for (const CandidateRequest& r : plan) {
    for (int i = 0; i < r.count; ++i) {
      specs.push_back(MotionSpec{r.class_id, viewpoint, r.seed, i, options});
    }
  }
  MUGL_ASSIGN_OR_RETURN(std::vector<Motion> motions, generator.Generate(specs));
  std::vector<std::vector<Motion>> candidates(plan.size());
  size_t next = 0;
  for (size_t r = 0; r < plan.size(); ++r) {
    candidates[r].reserve(plan[r].count);
    for (int i = 0; i < plan[r].count; ++i) {
      candidates[r].push_back(std::move(motions[next++]));
    }
  }
  return candidates;
}

absl::StatusOr<Timeline> GenerateTimeline(const Generator& generator,
                                          const TimelineSpec& spec,
                                          const TimelineLimits& limits) {
  MUGL_RETURN_IF_ERROR(
      ValidateTimelineSpec(spec, limits, generator.num_classes()));
  if (spec.viewpoint < 0 || spec.viewpoint >= generator.num_viewpoints()) {
    return absl::InvalidArgumentError(
        absl::StrCat("viewpoint: ", spec.viewpoint, ", expected 0 .. ",
                     generator.num_viewpoints() - 1));
  }
  const std::vector<int>& people = generator.manifest().class_num_people;
  const std::vector<CandidateRequest> plan =
      PlanTimelineCandidates(spec, people);
  MUGL_ASSIGN_OR_RETURN(
      std::vector<std::vector<Motion>> candidates,
      GenerateTimelineCandidates(generator, plan, spec.viewpoint));
  return ComposeTimeline(spec, generator.skeleton(), people, candidates);
}

}  // namespace mugl
