// Motions for the exporter tests: a Generator over a random checkpoint
// (always available) and one over the published weights (when
// ../shared/mugl-official is present), each made once per test binary, plus
// their export contexts and a fresh temporary folder. This header includes
// no LibTorch header; test_motions.cc does the checkpoint work.
//
// Test-only. The generators are immutable once made and may be shared.
#ifndef MUGL_TESTS_MOTION_EXPORT_TEST_MOTIONS_H_
#define MUGL_TESTS_MOTION_EXPORT_TEST_MOTIONS_H_

#include <string>
#include <vector>

#include "model/generator.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl::testing {

// The file the published generator needs (for MUGL_SKIP_WITHOUT_SHARED).
inline constexpr char kPublishedWeightsFile[] = "model_199.pt";

// A generator over MakeRandomCheckpoint(SyntheticManifest("random-export-
// test"), 11). Aborts the test binary if it cannot be made.
const Generator& RandomGenerator();

// A generator over the published release, or nullptr if it is absent (the
// caller skips). Aborts if the release is present but does not import.
const Generator* PublishedGenerator();

// ExportContextFromManifest(generator.manifest()); aborts on error.
ExportContext ContextOf(const Generator& generator);

// GenerateRequest(...); aborts on error.
std::vector<Motion> Generate(const Generator& generator, int class_id,
                             uint64_t seed, int count,
                             const OutputOptions& options,
                             int64_t first_index = 0);

// The first class with `people` people.
int ClassWithPeople(const Generator& generator, int people);

// A new empty folder under $TMPDIR (or /tmp), removed at exit unless
// MUGL_KEEP_TEST_FILES is set.
std::string MakeTempDir();

// The whole file as bytes; empty if it cannot be read.
std::string ReadFileOrEmpty(const std::string& path);

}  // namespace mugl::testing

#endif  // MUGL_TESTS_MOTION_EXPORT_TEST_MOTIONS_H_
