// A model the server can serve: a mugl::Generator together with what the
// server derived from it when it was loaded. Requests pin one by holding a
// std::shared_ptr<const LoadedModel>; it lives until the last of them lets go,
// however many swaps happen meanwhile.
//
// Who may call it: the registry creates them; services, the scheduler and the
// reactors read them. Immutable once built; thread-safe to share.
#ifndef MUGL_SERVER_MODELS_LOADED_MODEL_H_
#define MUGL_SERVER_MODELS_LOADED_MODEL_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/time/time.h"
#include "model/generator.h"
#include "motion/class_lookup.h"

namespace mugl::server {

struct LoadedModel {
  LoadedModel(std::unique_ptr<const Generator> generator_in,
              std::string checkpoint_path_in, absl::Time loaded_at_in,
              uint64_t serial_in, std::string name_in = "mugl",
              int64_t version_in = 1)
      : generator(std::move(generator_in)),
        classes(generator->manifest().class_names),
        checkpoint_path(std::move(checkpoint_path_in)),
        loaded_at(loaded_at_in),
        serial(serial_in),
        name(std::move(name_in)),
        version(version_in) {}

  // The checkpoint's own identifier (its manifest's model_version, e.g.
  // "mugl-official-199"): what Motion.model_version and ModelInfo carry. Not
  // the integer `version` it is served as, nor a request's version selector.
  const std::string& checkpoint_id() const {
    return generator->model_version();
  }
  const Manifest& manifest() const { return generator->manifest(); }

  const std::unique_ptr<const Generator> generator;  // never null
  const ClassLookup classes;          // by id or case-insensitive name
  const std::string checkpoint_path;  // the file it was loaded from
  const absl::Time loaded_at;
  // 1 for the first model a registry loads, then 2, 3...: tells loads of the
  // same file apart.
  const uint64_t serial;
  // The model's name and the integer version it is served as
  // (GenerateRequest.model, .model_version).
  const std::string name;
  const int64_t version;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_MODELS_LOADED_MODEL_H_
