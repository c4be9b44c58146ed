// The manifest of mugl-dataset (docs/training.md, "Training on your own
// SMPL-X motion"): a UTF-8 text file, one sample per line, fields separated
// by tabs:
//
//   class <TAB> person1.npz [<TAB> person2.npz [<TAB> start_s [<TAB> end_s]]]
//
// class is a class id or name (resolved later against the checkpoint's
// classes); the paths are relative to the manifest's folder (or absolute);
// "-" or an empty field means "none" for person 2 and "not given" for the
// window's start and end (seconds into the files, start inclusive, end the
// last time kept). Lines that are empty or start with '#' are skipped; a
// trailing '\r' is dropped. Input is treated as hostile: sizes are capped
// and every problem is an InvalidArgument naming the source and line.
//
// Callers: train/smplx_dataset.cc (mugl-dataset), the fuzz target, tests.
// Pure functions, thread-safe, never throw.
#ifndef MUGL_TRAIN_SMPLX_MANIFEST_H_
#define MUGL_TRAIN_SMPLX_MANIFEST_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

// The most samples (lines that are not comments) one manifest may list, and
// the longest line, in bytes.
inline constexpr int kSmplxManifestMaxSamples = 1000000;
inline constexpr int kSmplxManifestMaxLineBytes = 8192;

struct SmplxManifestEntry {
  int line = 0;            // 1-based line number in the manifest
  std::string class_text;  // as written, surrounding spaces removed
  std::string person1;     // path, joined to the manifest's folder
  std::string person2;     // empty: none
  std::optional<double> start_seconds;
  std::optional<double> end_seconds;
};

// Parses manifest text. `source` names it in messages; `base_dir` is joined
// to relative paths (empty: left as they are). InvalidArgument ("<source>
// line N: ...") for: a line with fewer than 2 or more than 5 fields, an
// empty class or person-1 path, a path with a NUL byte, a start or end that
// is not a finite number >= 0, an end not after the start, a line longer
// than kSmplxManifestMaxLineBytes, more than kSmplxManifestMaxSamples
// samples, and a manifest with no sample at all.
absl::StatusOr<std::vector<SmplxManifestEntry>> ParseSmplxManifest(
    absl::string_view text, absl::string_view source,
    absl::string_view base_dir);

// Reads the file (ReadWholeFile, at most 64 MiB) and parses it with the
// file's folder as base_dir.
absl::StatusOr<std::vector<SmplxManifestEntry>> ReadSmplxManifest(
    const std::string& path);

}  // namespace mugl

#endif  // MUGL_TRAIN_SMPLX_MANIFEST_H_
