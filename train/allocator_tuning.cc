#include "train/allocator_tuning.h"

#include <malloc.h>

namespace mugl {

void TuneAllocatorForTraining() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, -1);  // as large as it gets: never trim
  mallopt(M_TOP_PAD, 64 << 20);
}

}  // namespace mugl
