// What the request fuzzers share: a small random checkpoint with the
// published architecture, loaded once as the server would serve it, and a
// quiet protobuf log (the parsers log some refusals, e.g. invalid UTF-8; the
// refusal is what is fuzzed, the line is noise).
//
// Who may call it: fuzz/request_fuzzer.cc, fuzz/json_request_fuzzer.cc,
// fuzz/timeline_request_fuzzer.cc.
// FuzzModel is built on first use (thread-safe static); the model is
// immutable.
#ifndef MUGL_FUZZ_FUZZ_MODEL_H_
#define MUGL_FUZZ_FUZZ_MODEL_H_

#include <cstdlib>
#include <memory>
#include <string>

#include "absl/time/clock.h"
#include "google/protobuf/stubs/logging.h"
#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "server/models/loaded_model.h"

namespace mugl::fuzz {

inline const server::LoadedModel& FuzzModel() {
  static const server::LoadedModel* model = [] {
    absl::StatusOr<Checkpoint> checkpoint =
        MakeRandomCheckpoint(SyntheticManifest("fuzz-random"), /*seed=*/1);
    if (!checkpoint.ok()) std::abort();
    GeneratorOptions options;
    options.num_threads = 1;
    absl::StatusOr<std::unique_ptr<Generator>> generator =
        Generator::Create(*checkpoint, options);
    if (!generator.ok()) std::abort();
    return new server::LoadedModel(std::move(*generator), "fuzz", absl::Now(),
                                   1);
  }();
  return *model;
}

inline void QuietProtobufLog() {
  google::protobuf::SetLogHandler(
      [](google::protobuf::LogLevel, const char*, int, const std::string&) {});
}

}  // namespace mugl::fuzz

#endif  // MUGL_FUZZ_FUZZ_MODEL_H_
