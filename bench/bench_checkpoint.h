// The checkpoint the benchmarks run: the published release imported from
// $MUGL_OFFICIAL_DIR (default ../shared/mugl-official), or, when it is
// absent, a random network of the same shape. Which one is said on stderr
// ("weights: published (DIR)" / "weights: random (no release at DIR)"), once.
//
// Who may call it: the programs in bench/. Built on first use (thread-safe
// static); immutable afterwards.
#ifndef MUGL_BENCH_BENCH_CHECKPOINT_H_
#define MUGL_BENCH_BENCH_CHECKPOINT_H_

#include "model/checkpoint.h"

namespace mugl::bench {

struct BenchWeights {
  Checkpoint checkpoint;
  bool published = false;
};

const BenchWeights& BenchCheckpoint();

}  // namespace mugl::bench

#endif  // MUGL_BENCH_BENCH_CHECKPOINT_H_
