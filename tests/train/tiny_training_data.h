// The small training file of the trainer tests: 24 training samples (8 of
// each of classes 0, 19 and 56: one-person, two-person, leg class)
// distilled from a random teacher network. Header-only; for tests in
// tests/train/.
#ifndef MUGL_TESTS_TRAIN_TINY_TRAINING_DATA_H_
#define MUGL_TESTS_TRAIN_TINY_TRAINING_DATA_H_

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>

#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "train/dataset.h"
#include "train/dataset_distill.h"

namespace mugl {

// Writes the file to `path` (a test failure if it cannot); `seed` is the
// distillation's.
inline void WriteTinyTrainingData(const std::string& path, uint64_t seed) {
  Checkpoint teacher = *MakeRandomCheckpoint(SyntheticManifest("teacher"), 3);
  GeneratorOptions g;
  g.num_threads = 1;
  std::unique_ptr<Generator> generator = *Generator::Create(teacher, g);
  DistillOptions o;
  o.per_class = 8;
  o.seed = seed;
  o.classes = {0, 19, 56};
  DistilledData data = *DistillDataset(*generator, o);
  EXPECT_TRUE(WriteMotionDataset(path, data.train).ok());
}

}  // namespace mugl

#endif  // MUGL_TESTS_TRAIN_TINY_TRAINING_DATA_H_
