#include "model/importer.h"

#include <fstream>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "model/mugl_net.h"
#include "model/torch_file_reader.h"
#include "motion/file_io.h"
#include "motion/npy.h"
#include "motion/sha256.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

// The largest class list or other text file the importer reads.
constexpr uint64_t kMaxTextFileBytes = uint64_t{1} << 20;

absl::StatusOr<std::string> ReadSmallTextFile(const std::string& path) {
  return ReadWholeFile(path, kMaxTextFileBytes);
}

}  // namespace

ImportSources SourcesInDirectory(const std::string& directory) {
  ImportSources s;
  s.weights_path = directory + "/model_199.pt";
  s.skeleton_path = directory + "/skeleton.npy";
  s.viewpoint_path = directory + "/viewpoint.npy";
  s.classes_path = directory + "/classes-ntu.tsv";
  if (!std::ifstream(s.classes_path))
    s.classes_path = directory + "/classes.txt";
  return s;
}

int PublishedClassPeople(int label) {
  const bool two = label == 19 || (label >= 49 && label <= 55) ||
                   (label >= 57 && label <= 59) ||
                   (label >= 105 && label <= 119);
  return two ? 2 : 1;
}

absl::Status ParseClassList(const std::string& text, Manifest* manifest) {
  manifest->class_names.clear();
  manifest->class_num_people.clear();
  manifest->class_ntu_action.clear();
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    line = absl::StripTrailingAsciiWhitespace(line);
    if (line.empty()) continue;
    const size_t colon = line.find(':');
    int label = 0;
    if (colon == absl::string_view::npos ||
        !absl::SimpleAtoi(line.substr(0, colon), &label) ||
        label != static_cast<int>(manifest->class_names.size())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "class list line ", line_number, ": want '",
          manifest->class_names.size(), ": name', got '", line, "'"));
    }
    manifest->class_names.emplace_back(
        absl::StripAsciiWhitespace(line.substr(colon + 1)));
    manifest->class_num_people.push_back(PublishedClassPeople(label));
  }
  return absl::OkStatus();
}

absl::Status ParseClassTable(const std::string& text, Manifest* manifest) {
  manifest->class_names.clear();
  manifest->class_num_people.clear();
  manifest->class_ntu_action.clear();
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    line = absl::StripTrailingAsciiWhitespace(line);
    if (line.empty() || line_number == 1) continue;  // header
    std::vector<std::string> fields = absl::StrSplit(line, '\t');
    int label = 0, people = 0, action = 0;
    if (fields.size() != 4 || !absl::SimpleAtoi(fields[0], &label) ||
        !absl::SimpleAtoi(fields[2], &people) || fields[1].size() < 2 ||
        !absl::SimpleAtoi(absl::string_view(fields[1]).substr(1), &action)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "class table line ", line_number,
          ": want 'label<TAB>Annn<TAB>people<TAB>name', got '", line, "'"));
    }
    if (label != static_cast<int>(manifest->class_names.size())) {
      return absl::InvalidArgumentError(absl::StrCat("class table line ",
                                                     line_number, ": label ",
                                                     label, " out of order"));
    }
    manifest->class_names.push_back(fields[3]);
    manifest->class_num_people.push_back(people);
    manifest->class_ntu_action.push_back(action);
  }
  return absl::OkStatus();
}

absl::StatusOr<Checkpoint> ImportPublished(const ImportSources& sources) {
  Checkpoint checkpoint;
  Manifest& m = checkpoint.manifest;
  m.model_version = sources.model_version;
  m.length_threshold = sources.length_threshold;
  m.fps = sources.fps;
  m.sizes = ArchitectureSizes{NetDims::kClasses, NetDims::kPeople,
                              NetDims::kJoints,  NetDims::kFrames,
                              NetDims::kLatent,  NetDims::kComponents};
  m.parents = {-1, 0, 0, 0,  1,  2,  3,  4,  5,  6,  7,  8,
               9,  9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15};

  MUGL_ASSIGN_OR_RETURN(NpyArray skeleton, ReadNpy(sources.skeleton_path));
  if (skeleton.shape != std::vector<int64_t>{NetDims::kJoints, 3}) {
    return absl::InvalidArgumentError(
        absl::StrCat(sources.skeleton_path, ": want shape (24, 3)"));
  }
  MUGL_ASSIGN_OR_RETURN(m.rest_pose, NpyAsFloats(skeleton));

  MUGL_ASSIGN_OR_RETURN(NpyArray views, ReadNpy(sources.viewpoint_path));
  if (views.shape.size() != 3 || views.shape[0] < 1 || views.shape[1] < 1 ||
      views.shape[2] < 6) {
    return absl::InvalidArgumentError(absl::StrCat(
        sources.viewpoint_path, ": want shape (cameras, frames, >= 6)"));
  }
  MUGL_ASSIGN_OR_RETURN(std::vector<float> all_views, NpyAsFloats(views));
  for (int64_t c = 0; c < views.shape[0]; ++c) {
    const size_t base =
        static_cast<size_t>(c) * views.shape[1] * views.shape[2];
    m.viewpoints.insert(m.viewpoints.end(), all_views.begin() + base,
                        all_views.begin() + base + 6);
  }

  MUGL_ASSIGN_OR_RETURN(std::string classes,
                        ReadSmallTextFile(sources.classes_path));
  const bool is_table = absl::EndsWith(sources.classes_path, ".tsv");
  MUGL_RETURN_IF_ERROR(is_table ? ParseClassTable(classes, &m)
                                : ParseClassList(classes, &m));

  MUGL_ASSIGN_OR_RETURN(checkpoint.weights,
                        ReadTorchStateDict(sources.weights_path));
  MuglNet net;
  MUGL_RETURN_IF_ERROR(net->LoadStateDict(checkpoint.weights));

  m.provenance.kind = "imported";
  // Only the file's name and content: importing the same release anywhere
  // gives the same checkpoint, byte for byte.
  m.provenance.source_file =
      sources.weights_path.substr(sources.weights_path.rfind('/') + 1);
  MUGL_ASSIGN_OR_RETURN(m.provenance.source_sha256,
                        Sha256FileHex(sources.weights_path));
  m.provenance.details = {{"release", "skelemoa/mugl"},
                          {"length_threshold_source", "published inference"}};
  MUGL_RETURN_IF_ERROR(ValidateManifest(m));
  return checkpoint;
}

}  // namespace mugl
