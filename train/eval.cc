#include "train/eval.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "motion/kinematics.h"
#include "motion/status_macros.h"
#include "train/mmd.h"

namespace mugl {
namespace {

constexpr int kT = DatasetDims::kFrames;
constexpr int kJ = DatasetDims::kJoints;

void MeanStd(const std::vector<double>& v, double* mean, double* stddev) {
  *mean = 0;
  *stddev = 0;
  if (v.empty()) return;
  for (double x : v) *mean += x;
  *mean /= v.size();
  for (double x : v) *stddev += (x - *mean) * (x - *mean);
  *stddev = std::sqrt(*stddev / v.size());
}

// Mean and standard deviation of the finite values of v (0, 0 if none).
void FiniteMeanStd(const std::vector<double>& v, double* mean, double* stddev) {
  std::vector<double> finite;
  for (double x : v) {
    if (std::isfinite(x)) finite.push_back(x);
  }
  MeanStd(finite, mean, stddev);
}

// a / b, or null when undefined.
nlohmann::json Ratio(double a, double b) {
  if (!std::isfinite(a) || !std::isfinite(b) || b == 0) return nullptr;
  return a / b;
}

}  // namespace

MmdSummary SummarizeClasses(const std::vector<ClassEval>& classes, int people) {
  std::vector<double> a, s, au, su;
  for (const ClassEval& e : classes) {
    if (people != 0 && e.num_people != people) continue;
    a.push_back(e.mmd_a);
    s.push_back(e.mmd_s);
    au.push_back(e.mmd_a_unbiased);
    su.push_back(e.mmd_s_unbiased);
  }
  MmdSummary m;
  m.classes = static_cast<int>(a.size());
  FiniteMeanStd(a, &m.mmd_a_mean, &m.mmd_a_std);
  FiniteMeanStd(s, &m.mmd_s_mean, &m.mmd_s_std);
  FiniteMeanStd(au, &m.mmd_a_unbiased_mean, &m.mmd_a_unbiased_std);
  FiniteMeanStd(su, &m.mmd_s_unbiased_mean, &m.mmd_s_unbiased_std);
  return m;
}

void MotionPositions(const Motion& m, std::vector<float>* out) {
  const size_t frame = static_cast<size_t>(m.num_people) * kJ * 3;
  for (int t = 0; t < kT; ++t) {
    const int src = std::min(t, m.num_frames - 1);
    out->insert(out->end(), m.joints.begin() + src * frame,
                m.joints.begin() + (src + 1) * frame);
  }
}

LengthStats ComputeLengthStats(std::vector<int> lengths) {
  LengthStats s;
  if (lengths.empty()) return s;
  std::sort(lengths.begin(), lengths.end());
  std::vector<double> as_double(lengths.begin(), lengths.end());
  MeanStd(as_double, &s.mean, &s.stddev);
  s.min = lengths.front();
  s.max = lengths.back();
  s.median = lengths[lengths.size() / 2];
  return s;
}

void DatasetPositions(const MotionDataset& data, int64_t i, int people,
                      std::vector<float>* out) {
  const size_t s = static_cast<size_t>(i);
  const int length = std::max(1, data.lengths[s]);
  std::vector<float> frame(static_cast<size_t>(people) * kJ * 3);
  std::vector<Skeleton> skeletons;
  for (int p = 0; p < people; ++p) {
    const float* rest = data.mean_pose.data() + s * 144 + p * 72;
    // The rest pose is finite (the data was validated), so this succeeds.
    skeletons.push_back(
        *MakeSkeleton(std::vector<float>(rest, rest + 72),
                      std::vector<int>(kMuglParents, kMuglParents + kJ)));
  }
  for (int t = 0; t < kT; ++t) {
    const int src = std::min(t, length - 1);
    for (int p = 0; p < people; ++p) {
      float* joints = frame.data() + p * kJ * 3;
      ForwardKinematicsRot6d(
          skeletons[p], data.rot6d.data() + (s * kT + src) * 288 + p * kJ * 6,
          joints);
      const float* root = data.root.data() + (s * kT + src) * 6 + p * 3;
      for (int j = 0; j < kJ; ++j) {
        for (int a = 0; a < 3; ++a) joints[j * 3 + a] += root[a];
      }
    }
    out->insert(out->end(), frame.begin(), frame.end());
  }
}

absl::StatusOr<EvalReport> Evaluate(const Generator& generator,
                                    const MotionDataset& held_out,
                                    const EvalOptions& options) {
  const Manifest& manifest = generator.manifest();
  std::map<int, std::vector<int64_t>> by_class;
  for (int64_t i = 0; i < held_out.size; ++i) {
    by_class[held_out.labels[i]].push_back(i);
  }
  std::vector<int> classes = options.classes;
  if (classes.empty()) {
    for (const auto& [c, members] : by_class) classes.push_back(c);
  }
  if (classes.empty()) {
    return absl::InvalidArgumentError("the held-out data has no samples");
  }
  const std::vector<double> bandwidths = PublishedBandwidths();
  EvalReport report;
  report.model_version = manifest.model_version;
  report.checkpoint_sha256 = generator.content_checksum();
  std::vector<double> gaps;
  for (int c : classes) {
    auto it = by_class.find(c);
    if (it == by_class.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("class ", c, " has no held-out samples"));
    }
    if (c < 0 || c >= generator.num_classes()) {
      return absl::InvalidArgumentError(
          absl::StrCat("class ", c, " is not in the checkpoint"));
    }
    std::vector<int64_t> members = it->second;
    if (options.max_per_class > 0 &&
        static_cast<int>(members.size()) > options.max_per_class) {
      members.resize(options.max_per_class);
    }
    const int n = static_cast<int>(members.size());
    ClassEval e;
    e.class_id = c;
    e.name = manifest.class_names[c];
    e.num_people = manifest.class_num_people[c];
    e.count = n;
    const int dim = e.num_people * kJ * 3;

    std::vector<float> real;
    std::vector<int> real_lengths;
    for (int64_t i : members) {
      DatasetPositions(held_out, i, e.num_people, &real);
      real_lengths.push_back(held_out.lengths[i]);
    }
    OutputOptions output;
    output.include_rotations = false;
    MUGL_ASSIGN_OR_RETURN(std::vector<Motion> motions,
                          generator.GenerateRequest(c, options.seed, n,
                                                    options.viewpoint, output));
    std::vector<float> generated;
    std::vector<int> generated_lengths;
    for (const Motion& m : motions) {
      MotionPositions(m, &generated);
      generated_lengths.push_back(m.num_frames);
    }
    MUGL_ASSIGN_OR_RETURN(MmdResult a,
                          MmdA(generated, n, real, n, kT, dim, bandwidths));
    MUGL_ASSIGN_OR_RETURN(MmdResult s,
                          MmdS(generated, n, real, n, kT, dim, bandwidths));
    e.mmd_a = a.value;
    e.mmd_s = s.value;
    e.mmd_a_unbiased = a.value_unbiased;
    e.mmd_s_unbiased = s.value_unbiased;
    e.real_length = ComputeLengthStats(real_lengths);
    e.generated_length = ComputeLengthStats(generated_lengths);
    gaps.push_back(std::abs(e.generated_length.mean - e.real_length.mean));
    report.classes.push_back(std::move(e));
  }
  report.overall = SummarizeClasses(report.classes, 0);
  report.one_person = SummarizeClasses(report.classes, 1);
  report.two_person = SummarizeClasses(report.classes, 2);
  report.mmd_a_mean = report.overall.mmd_a_mean;
  report.mmd_a_std = report.overall.mmd_a_std;
  report.mmd_s_mean = report.overall.mmd_s_mean;
  report.mmd_s_std = report.overall.mmd_s_std;
  double unused;
  MeanStd(gaps, &report.length_gap, &unused);
  return report;
}

namespace {

nlohmann::json Finite(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

nlohmann::json SummaryJson(const MmdSummary& m) {
  auto pair = [](double mean, double stddev) {
    return nlohmann::json{{"mean", mean}, {"std", stddev}};
  };
  return {
      {"classes", m.classes},
      {"mmd_a", pair(m.mmd_a_mean, m.mmd_a_std)},
      {"mmd_s", pair(m.mmd_s_mean, m.mmd_s_std)},
      {"mmd_a_unbiased", pair(m.mmd_a_unbiased_mean, m.mmd_a_unbiased_std)},
      {"mmd_s_unbiased", pair(m.mmd_s_unbiased_mean, m.mmd_s_unbiased_std)}};
}

std::string SummaryLine(const std::string& label, const MmdSummary& m) {
  return absl::StrFormat(
      "%-11s (%3d classes): MMD-A %.4f+-%.4f  MMD-S %.4f+-%.4f  "
      "unbiased: MMD-A %.4f+-%.4f  MMD-S %.4f+-%.4f\n",
      label, m.classes, m.mmd_a_mean, m.mmd_a_std, m.mmd_s_mean, m.mmd_s_std,
      m.mmd_a_unbiased_mean, m.mmd_a_unbiased_std, m.mmd_s_unbiased_mean,
      m.mmd_s_unbiased_std);
}

}  // namespace

nlohmann::json EvalReportToJson(const EvalReport& r) {
  auto lengths = [](const LengthStats& s) {
    return nlohmann::json{{"mean", s.mean},
                          {"std", s.stddev},
                          {"min", s.min},
                          {"median", s.median},
                          {"max", s.max}};
  };
  nlohmann::json classes = nlohmann::json::array();
  for (const ClassEval& e : r.classes) {
    classes.push_back({{"class_id", e.class_id},
                       {"name", e.name},
                       {"num_people", e.num_people},
                       {"count", e.count},
                       {"mmd_a", e.mmd_a},
                       {"mmd_s", e.mmd_s},
                       {"mmd_a_unbiased", Finite(e.mmd_a_unbiased)},
                       {"mmd_s_unbiased", Finite(e.mmd_s_unbiased)},
                       {"real_length", lengths(e.real_length)},
                       {"generated_length", lengths(e.generated_length)}});
  }
  const nlohmann::json overall = SummaryJson(r.overall);
  return {{"model_version", r.model_version},
          {"checkpoint_sha256", r.checkpoint_sha256},
          {"mmd_a", overall["mmd_a"]},
          {"mmd_s", overall["mmd_s"]},
          {"mmd_a_unbiased", overall["mmd_a_unbiased"]},
          {"mmd_s_unbiased", overall["mmd_s_unbiased"]},
          {"one_person", SummaryJson(r.one_person)},
          {"two_person", SummaryJson(r.two_person)},
          {"length_gap", r.length_gap},
          {"classes", classes}};
}

nlohmann::json EvalRatioJson(const EvalReport& r, const EvalReport& first) {
  auto four = [](const MmdSummary& a, const MmdSummary& b) {
    return nlohmann::json{
        {"mmd_a", Ratio(a.mmd_a_mean, b.mmd_a_mean)},
        {"mmd_s", Ratio(a.mmd_s_mean, b.mmd_s_mean)},
        {"mmd_a_unbiased", Ratio(a.mmd_a_unbiased_mean, b.mmd_a_unbiased_mean)},
        {"mmd_s_unbiased",
         Ratio(a.mmd_s_unbiased_mean, b.mmd_s_unbiased_mean)}};
  };
  nlohmann::json j = four(r.overall, first.overall);
  j["one_person"] = four(r.one_person, first.one_person);
  j["two_person"] = four(r.two_person, first.two_person);
  j["length_gap"] = Ratio(r.length_gap, first.length_gap);
  return j;
}

std::string EvalReportTable(const EvalReport& r) {
  std::string out =
      absl::StrFormat("%-5s %-28s %2s %5s %8s %8s %8s %8s  %-22s %-22s\n",
                      "class", "name", "P", "n", "MMD-A", "MMD-S", "MMD-A_u",
                      "MMD-S_u", "length held-out", "length generated");
  auto lengths = [](const LengthStats& s) {
    return absl::StrFormat("%5.1f+-%4.1f [%d..%d]", s.mean, s.stddev, s.min,
                           s.max);
  };
  for (const ClassEval& e : r.classes) {
    absl::StrAppendFormat(
        &out, "%5d %-28.28s %2d %5d %8.4f %8.4f %8.4f %8.4f  %-22s %-22s\n",
        e.class_id, e.name, e.num_people, e.count, e.mmd_a, e.mmd_s,
        e.mmd_a_unbiased, e.mmd_s_unbiased, lengths(e.real_length),
        lengths(e.generated_length));
  }
  absl::StrAppendFormat(
      &out,
      "overall (%d classes, mean+-std over classes): MMD-A %.4f+-%.4f  "
      "MMD-S %.4f+-%.4f  mean |length gap| %.2f frames\n",
      r.classes.size(), r.mmd_a_mean, r.mmd_a_std, r.mmd_s_mean, r.mmd_s_std,
      r.length_gap);
  out += SummaryLine("all", r.overall);
  out += SummaryLine("one-person", r.one_person);
  out += SummaryLine("two-person", r.two_person);
  return out;
}

std::string EvalComparisonTable(const std::vector<EvalReport>& reports,
                                const std::vector<std::string>& names) {
  if (reports.empty()) return "";
  auto letter = [](size_t k) {
    return absl::StrCat("(", std::string(1, static_cast<char>('a' + k % 26)),
                        ")");
  };
  std::string out = "summary (mean over classes):\n";
  for (size_t k = 0; k < reports.size(); ++k) {
    absl::StrAppendFormat(
        &out, "  %s %s\n", letter(k),
        k < names.size() ? names[k] : reports[k].model_version);
  }
  absl::StrAppendFormat(&out, "%-20s %-8s", "classes", "measure");
  for (size_t k = 0; k < reports.size(); ++k) {
    absl::StrAppendFormat(&out, " %9s", letter(k));
  }
  for (size_t k = 1; k < reports.size(); ++k) {
    absl::StrAppendFormat(&out, " %9s", letter(k) + "/" + letter(0));
  }
  out += "\n";
  auto row = [&](const std::string& group, const std::string& measure,
                 auto value) {
    absl::StrAppendFormat(&out, "%-20s %-8s", group, measure);
    for (const EvalReport& r : reports) {
      absl::StrAppendFormat(&out, " %9.4f", value(r));
    }
    for (size_t k = 1; k < reports.size(); ++k) {
      const nlohmann::json q = Ratio(value(reports[k]), value(reports[0]));
      if (q.is_null()) {
        absl::StrAppendFormat(&out, " %9s", "-");
      } else {
        absl::StrAppendFormat(&out, " %9.2f", q.get<double>());
      }
    }
    out += "\n";
  };
  struct Group {
    const char* label;
    const MmdSummary EvalReport::*summary;
  };
  for (const Group& g : {Group{"all", &EvalReport::overall},
                         Group{"one-person", &EvalReport::one_person},
                         Group{"two-person", &EvalReport::two_person}}) {
    const std::string label =
        absl::StrCat(g.label, " (", (reports[0].*g.summary).classes, ")");
    row(label, "MMD-A",
        [&](const EvalReport& r) { return (r.*g.summary).mmd_a_mean; });
    row(label, "MMD-S",
        [&](const EvalReport& r) { return (r.*g.summary).mmd_s_mean; });
    row(label, "MMD-A_u", [&](const EvalReport& r) {
      return (r.*g.summary).mmd_a_unbiased_mean;
    });
    row(label, "MMD-S_u", [&](const EvalReport& r) {
      return (r.*g.summary).mmd_s_unbiased_mean;
    });
  }
  row("all", "len gap", [](const EvalReport& r) { return r.length_gap; });
  return out;
}

}  // namespace mugl
