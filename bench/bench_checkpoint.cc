#include "bench/bench_checkpoint.h"

#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>

#include "model/importer.h"
#include "model/random_checkpoint.h"

namespace mugl::bench {

const BenchWeights& BenchCheckpoint() {
  static const BenchWeights* weights = [] {
    const char* env = std::getenv("MUGL_OFFICIAL_DIR");
    const std::string dir = env ? env : MUGL_SHARED_DIR;
    auto* out = new BenchWeights;
    absl::StatusOr<Checkpoint> imported =
        ImportPublished(SourcesInDirectory(dir));
    if (imported.ok()) {
      std::cerr << "weights: published (" << dir << ")\n";
      out->checkpoint = *std::move(imported);
      out->published = true;
    } else {
      std::cerr << "weights: random (no release at " << dir << ")\n";
      out->checkpoint = *MakeRandomCheckpoint(SyntheticManifest("bench"), 1);
    }
    return out;
  }();
  return *weights;
}

}  // namespace mugl::bench
