// Turns the published MUGL release (legacy or zip torch.save state dict, rest
// pose, viewpoints, class table) into a native Checkpoint with a complete
// manifest. Used by the mugl-import tool and by tests. Stateless; thread-safe.
#ifndef MUGL_MODEL_IMPORTER_H_
#define MUGL_MODEL_IMPORTER_H_

#include <string>

#include "absl/status/statusor.h"
#include "model/checkpoint.h"

namespace mugl {

struct ImportSources {
  std::string weights_path;    // model_199.pt (legacy or zip state dict)
  std::string skeleton_path;   // skeleton.npy, (24, 3)
  std::string viewpoint_path;  // viewpoint.npy, (3, 32, 288)
  std::string classes_path;  // classes-ntu.tsv: label, ntu_action, people, name
  std::string model_version = "mugl-official-199";
  float length_threshold = 0.975f;  // the published inference's threshold
  float fps = 7.5f;                 // a quarter of NTU RGB+D's 30 fps
};

// The file names of the release inside `directory` (classes-ntu.tsv when it
// exists there, else classes.txt).
ImportSources SourcesInDirectory(const std::string& directory);

// Reads and checks every source; the state dict must load into the MUGL
// network (every name and shape). Provenance records the weights file and its
// sha256.
absl::StatusOr<Checkpoint> ImportPublished(const ImportSources& sources);

// Parses classes-ntu.tsv into the manifest's class fields.
absl::Status ParseClassTable(const std::string& text, Manifest* manifest);
// Parses "index: name" lines (classes.txt) into the manifest's class fields.
absl::Status ParseClassList(const std::string& text, Manifest* manifest);

// People in the published network's label `label`: 2 for the 26 two-person
// labels 19, 49..55, 57..59 and 105..119, else 1 (ARCHITECTURE.md).
int PublishedClassPeople(int label);

}  // namespace mugl

#endif  // MUGL_MODEL_IMPORTER_H_
