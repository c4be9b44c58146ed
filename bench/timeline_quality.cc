// Seam quality of timelines (issue 24, docs/timelines.md "Figures"): over
// many random timelines with fixed seeds, the per-joint speed jump
// |s_t - s_(t-1)| (s = |p_t - p_(t-1)| fps) and acceleration magnitude
// |p_t - 2 p_(t-1) + p_(t-2)| fps^2 at the seams (the two frames whose
// stencil crosses a seam) and over each blend window, against their
// distribution inside the model's own motions (the candidates, every
// frame), at native fps; foot sliding (a foot joint within 3 cm of the
// lowest foot height nearby that moves more than 2 cm a frame horizontally)
// at seams against inside; the two people's distance jump at seams against
// inside two-person clips; and how far each segment's duration is from its
// request. Prints p50/p95/p99 and the p95 ratios (goal <= 1).
//
//   build/bench/timeline_quality [--timelines 200] [--window 6]
//       [--translation_window 6] [--region N]
//       [--svg docs/images/timeline_seams.svg]
// (--region: frames after a seam counted as its window; default the longer
// blend window.)
//
// Published weights when ../shared/mugl-official is present (or
// MUGL_OFFICIAL_DIR), else a random network. --svg writes the speed of a few
// joints across the seams of one timeline, hard cut against blended.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_checkpoint.h"
#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/timeline_generator.h"
#include "motion/file_io.h"
#include "motion/timeline/timeline_compose.h"
#include "motion/timeline/timeline_plan.h"
#include "train/svg_plot.h"

namespace mugl {
namespace {

constexpr int kJ = 24;
constexpr int kFeet[4] = {7, 8, 10, 11};
constexpr float kFootNearGround = 0.03f;  // m
constexpr float kFootSlideStep = 0.02f;   // m per native frame
constexpr int kGroundWindow = 15;         // frames either side

struct Samples {
  std::vector<float> speed_jump, acceleration, distance_jump;
  int64_t foot_frames = 0, foot_slides = 0;
  double SlideRate() const {
    return foot_frames ? static_cast<double>(foot_slides) / foot_frames : 0;
  }
};

float Percentile(std::vector<float> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

const float* JointAt(const Motion& m, int t, int p, int j) {
  return &m.joints[((static_cast<size_t>(t) * m.num_people + p) * kJ + j) * 3];
}

float Norm(float x, float y, float z) {
  return std::sqrt(x * x + y * y + z * z);
}

// Metrics of frame t (>= 2) of person p into `out`.
void AddFrame(const Motion& m, int t, int p, float fps, Samples* out) {
  for (int j = 0; j < kJ; ++j) {
    const float* a = JointAt(m, t - 2, p, j);
    const float* b = JointAt(m, t - 1, p, j);
    const float* c = JointAt(m, t, p, j);
    const float s1 = Norm(b[0] - a[0], b[1] - a[1], b[2] - a[2]) * fps;
    const float s2 = Norm(c[0] - b[0], c[1] - b[1], c[2] - b[2]) * fps;
    out->speed_jump.push_back(std::fabs(s2 - s1));
    out->acceleration.push_back(Norm(c[0] - 2 * b[0] + a[0],
                                     c[1] - 2 * b[1] + a[1],
                                     c[2] - 2 * b[2] + a[2]) *
                                fps * fps);
  }
}

// Foot sliding of frame t (>= 1) of person p.
void AddFeet(const Motion& m, int t, int p, Samples* out) {
  // Camera frame: y points down, so the ground is the largest foot y.
  float ground = -1e9f;
  const int lo = std::max(0, t - kGroundWindow);
  const int hi = std::min(m.num_frames - 1, t + kGroundWindow);
  for (int u = lo; u <= hi; ++u) {
    for (int f : kFeet) ground = std::max(ground, JointAt(m, u, p, f)[1]);
  }
  for (int f : kFeet) {
    const float* a = JointAt(m, t - 1, p, f);
    const float* b = JointAt(m, t, p, f);
    if (a[1] < ground - kFootNearGround || b[1] < ground - kFootNearGround) {
      continue;
    }
    ++out->foot_frames;
    if (std::hypot(b[0] - a[0], b[2] - a[2]) > kFootSlideStep) {
      ++out->foot_slides;
    }
  }
}

void AddDistance(const Motion& m, int t, Samples* out) {
  if (m.num_people < 2 || t < 1) return;
  auto distance = [&](int u) {
    const float* a = JointAt(m, u, 0, 0);
    const float* b = JointAt(m, u, 1, 0);
    return std::hypot(a[0] - b[0], a[2] - b[2]);
  };
  out->distance_jump.push_back(std::fabs(distance(t) - distance(t - 1)));
}

const Checkpoint& QualityCheckpoint(bool* published) {
  *published = bench::BenchCheckpoint().published;
  return bench::BenchCheckpoint().checkpoint;
}

// A random timeline: 10 segments, about half two-person, 2 to 8 s (or one
// in ten the model's own length).
TimelineSpec RandomSpec(uint64_t seed, const std::vector<int>& people) {
  std::mt19937_64 rng(seed);
  std::vector<int> one, two;
  for (size_t c = 0; c < people.size(); ++c) {
    (people[c] == 2 ? two : one).push_back(static_cast<int>(c));
  }
  TimelineSpec spec;
  spec.seed = seed;
  for (int s = 0; s < 10; ++s) {
    const std::vector<int>& pool = (rng() % 2 == 0) ? two : one;
    TimelineSegment segment;
    segment.class_id = pool[rng() % pool.size()];
    if (rng() % 10 != 0) segment.seconds = 2.0 + (rng() % 601) / 100.0;
    spec.segments.push_back(segment);
  }
  return spec;
}

int Run(int argc, char** argv) {
  int timelines = 200;
  TimelineComposeOptions options;
  std::string svg;
  int region = 0;  // frames after a seam counted as its window (0: the blend's)
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--timelines")
      timelines = std::atoi(argv[i + 1]);
    else if (flag == "--window")
      options.windows.rotation = options.windows.translation =
          std::atof(argv[i + 1]);
    else if (flag == "--translation_window")
      options.windows.translation = std::atof(argv[i + 1]);
    else if (flag == "--svg")
      svg = argv[i + 1];
    else if (flag == "--region")
      region = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "unknown flag %s\n", flag.c_str());
      return 2;
    }
  }
  bool published = false;
  const Checkpoint& checkpoint = QualityCheckpoint(&published);
  auto made = Generator::Create(checkpoint, {DecodePath::kFast, 2});
  if (!made.ok()) return 1;
  const Generator& generator = **made;
  const std::vector<int>& people = generator.manifest().class_num_people;
  std::printf(
      "weights: %s; %d timelines of 10 segments; windows %.1f "
      "(rotations) %.1f (translations) native frames\n",
      published ? "published" : "random", timelines, options.windows.rotation,
      options.windows.translation);
  Samples inside, seam, window;
  int worst_duration = 0;
  int64_t seams = 0;
  for (int n = 0; n < timelines; ++n) {
    TimelineSpec spec = RandomSpec(1000 + n, people);
    auto plan = PlanTimelineCandidates(spec, people);
    auto candidates = GenerateTimelineCandidates(generator, plan, 0);
    if (!candidates.ok()) return 1;
    auto timeline = ComposeTimelineWithOptions(spec, generator.skeleton(),
                                               people, *candidates, options);
    if (!timeline.ok()) {
      std::fprintf(stderr, "%s\n", timeline.status().ToString().c_str());
      return 1;
    }
    const float fps = generator.manifest().fps;
    for (const auto& list : *candidates) {
      for (const Motion& c : list) {
        for (int t = 1; t < c.num_frames; ++t) {
          for (int p = 0; p < c.num_people; ++p) {
            if (t >= 2) AddFrame(c, t, p, fps, &inside);
            AddFeet(c, t, p, &inside);
          }
          AddDistance(c, t, &inside);
        }
      }
    }
    const Motion& m = timeline->motion;
    for (const TimelineSeam& s : timeline->seams) {
      ++seams;
      for (int t = s.frame; t <= s.frame + 1 && t < m.num_frames; ++t) {
        if (t >= 2) AddFrame(m, t, s.person, fps, &seam);
        AddFeet(m, t, s.person, &seam);
        if (s.person == 0) AddDistance(m, t, &seam);
      }
      const int end =
          s.frame +
          (region > 0
               ? region
               : static_cast<int>(std::ceil(std::max(
                     options.windows.rotation, options.windows.translation))));
      for (int t = s.frame; t <= end && t < m.num_frames; ++t) {
        if (t >= 2) AddFrame(m, t, s.person, fps, &window);
        AddFeet(m, t, s.person, &window);
        if (s.person == 0) AddDistance(m, t, &window);
      }
    }
    for (size_t s = 0; s < spec.segments.size(); ++s) {
      const int asked = SegmentOutputFrames(spec.segments[s], spec.options);
      if (asked > 0) {
        worst_duration = std::max(
            worst_duration, std::abs(timeline->segments[s].num_frames - asked));
      }
    }
  }
  auto row = [&](const char* name, const std::vector<float>& in,
                 const std::vector<float>& at, const std::vector<float>& win) {
    const float p95 = Percentile(in, 0.95);
    std::printf(
        "%-22s inside p50 %7.3f p95 %7.3f p99 %7.3f | seam p50 %7.3f "
        "p95 %7.3f p99 %7.3f | ratio p95 seam %.2f window %.2f\n",
        name, Percentile(in, 0.5), p95, Percentile(in, 0.99),
        Percentile(at, 0.5), Percentile(at, 0.95), Percentile(at, 0.99),
        p95 > 0 ? Percentile(at, 0.95) / p95 : 0,
        p95 > 0 ? Percentile(win, 0.95) / p95 : 0);
  };
  std::printf(
      "seams: %lld (segment boundaries and chained clips, both "
      "people)\n",
      static_cast<long long>(seams));
  row("speed jump (m/s)", inside.speed_jump, seam.speed_jump,
      window.speed_jump);
  row("acceleration (m/s^2)", inside.acceleration, seam.acceleration,
      window.acceleration);
  row("distance jump (m)", inside.distance_jump, seam.distance_jump,
      window.distance_jump);
  std::printf(
      "foot sliding            inside %.4f of %lld grounded foot "
      "frames | seam %.4f of %lld | window %.4f | ratio seam %.2f "
      "window %.2f\n",
      inside.SlideRate(), static_cast<long long>(inside.foot_frames),
      seam.SlideRate(), static_cast<long long>(seam.foot_frames),
      window.SlideRate(),
      inside.SlideRate() > 0 ? seam.SlideRate() / inside.SlideRate() : 0,
      inside.SlideRate() > 0 ? window.SlideRate() / inside.SlideRate() : 0);
  std::printf("durations: worst |frames - request| = %d frame(s)\n",
              worst_duration);

  if (!svg.empty()) {
    // One timeline, hard cut (window 0) against blended: the speed of the
    // right wrist, right ankle and pelvis of person 1.
    TimelineSpec spec;
    spec.seed = 4;
    spec.segments = {{58, 3.0, 0}, {55, 3.0, 0}, {9, 3.0, 0}, {52, 3.0, 0}};
    auto plan = PlanTimelineCandidates(spec, people);
    auto candidates = GenerateTimelineCandidates(generator, plan, 0);
    if (!candidates.ok()) return 1;
    TimelineComposeOptions cut;
    cut.windows.rotation = cut.windows.translation = 0;
    auto hard = ComposeTimelineWithOptions(spec, generator.skeleton(), people,
                                           *candidates, cut);
    auto blended = ComposeTimelineWithOptions(spec, generator.skeleton(),
                                              people, *candidates, options);
    if (!hard.ok() || !blended.ok()) return 1;
    std::vector<LineSeries> series;
    const float fps = generator.manifest().fps;
    const struct {
      int joint;
      const char* name;
    } joints[] = {{21, "right wrist"}, {8, "right ankle"}, {0, "pelvis"}};
    for (const auto& joint : joints) {
      for (int which = 0; which < 2; ++which) {
        const Motion& m = which == 0 ? hard->motion : blended->motion;
        LineSeries line;
        line.name =
            std::string(joint.name) + (which == 0 ? ", hard cut" : ", blended");
        for (int t = 1; t < m.num_frames; ++t) {
          const float* a = JointAt(m, t - 1, 0, joint.joint);
          const float* b = JointAt(m, t, 0, joint.joint);
          line.x.push_back(t / fps);
          line.y.push_back(Norm(b[0] - a[0], b[1] - a[1], b[2] - a[2]) * fps);
        }
        series.push_back(std::move(line));
      }
    }
    ChartOptions chart;
    chart.title =
        "Person 1's joint speeds across seams (walking towards, "
        "shaking hands, clapping, hugging; 3 s each; seed 4)";
    chart.x_label = "time (s); person 1's seams at";
    for (const TimelineSeam& s : blended->seams) {
      if (s.person == 0) {
        chart.x_label += " " + std::to_string(s.frame / fps).substr(0, 4);
      }
    }
    chart.x_label += " s";
    chart.y_label = "speed (m/s)";
    absl::Status written =
        WriteFileAtomically(svg, LineChartSvg(series, chart));
    if (!written.ok()) {
      std::fprintf(stderr, "%s\n", written.ToString().c_str());
      return 1;
    }
    std::printf("wrote %s; person 1's seams at frames:", svg.c_str());
    for (const TimelineSeam& s : blended->seams) {
      if (s.person == 0) std::printf(" %d", s.frame);
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace
}  // namespace mugl

int main(int argc, char** argv) { return mugl::Run(argc, argv); }
