// glibc malloc settings for a training process. A training step allocates
// and frees the same few hundred tensors every time, some of several
// megabytes; glibc's defaults hand allocations above its mmap threshold
// (dynamic, at most 32 MiB) back to the kernel on free and trim the heap's
// top, so every step page-faults its activations in again (measured: a
// quarter of a step's time in the kernel's page-fault path). Keeping them
// in the heap makes the memory of one step the next one's.
//
// Who may call it: a training or benchmark program's main, before it
// allocates tensors. Not thread-safe (mallopt).
#ifndef MUGL_TRAIN_ALLOCATOR_TUNING_H_
#define MUGL_TRAIN_ALLOCATOR_TUNING_H_

namespace mugl {

// mmap only above 32 MiB (glibc's ceiling for the setting), never trim the
// heap's top, grow it 64 MiB at a time.
void TuneAllocatorForTraining();

}  // namespace mugl

#endif  // MUGL_TRAIN_ALLOCATOR_TUNING_H_
