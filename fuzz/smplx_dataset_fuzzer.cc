// Fuzzes mugl-dataset's two parsers of user files: the manifest
// (train/smplx_manifest.h) and the SMPL-X motion file (.npz,
// train/smplx_motion_file.h); the same bytes go to both. What the motion
// reader accepts must hold what it promises: T frames of 24 finite
// axis-angle joints, T x 3 finite translations, a frame rate in range,
// rest joints empty or 24 x 3.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "train/smplx_manifest.h"
#include "train/smplx_motion_file.h"

namespace {

bool AllFinite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const absl::string_view bytes(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<std::vector<mugl::SmplxManifestEntry>> entries =
      mugl::ParseSmplxManifest(bytes, "fuzz.tsv", "/base");
  if (entries.ok()) {
    if (entries->empty()) std::abort();
    for (const mugl::SmplxManifestEntry& e : *entries) {
      if (e.class_text.empty() || e.person1.empty() || e.line < 1) std::abort();
      if (e.end_seconds && *e.end_seconds <= e.start_seconds.value_or(0.0)) {
        std::abort();
      }
    }
  }
  absl::StatusOr<mugl::SmplxMotionFile> file =
      mugl::ParseSmplxMotionFile(bytes, "fuzz.npz");
  if (file.ok()) {
    const size_t t = static_cast<size_t>(file->num_frames);
    if (t < 1 || file->pose.size() != t * 72 || file->trans.size() != t * 3 ||
        !(file->fps > 0 && file->fps <= mugl::kSmplxFileMaxFps) ||
        !(file->rest_joints.empty() || file->rest_joints.size() == 72) ||
        !AllFinite(file->pose) || !AllFinite(file->trans) ||
        !AllFinite(file->betas) || !AllFinite(file->rest_joints)) {
      std::abort();
    }
  }
  return 0;
}
