// Human-readable renderings of the server's descriptions (ModelInfo, the
// action list, the model list) and their JSON form, for mugl-client's output.
//
// Who may call it: the client's commands. Pure; thread-safe.
#ifndef MUGL_CLIENT_CLI_MODEL_INFO_TEXT_H_
#define MUGL_CLIENT_CLI_MODEL_INFO_TEXT_H_

#include <google/protobuf/message.h>

#include <string>

#include "mugl/v1/motion.pb.h"

namespace mugl::client {

// "model_version     mugl-official-199\n..." one field per line.
std::string ModelInfoText(const v1::ModelInfo& info);

// " id  people  ntu  name" and one line per action.
std::string ActionsText(const v1::ListActionsResponse& actions);

// ListModels as a table: one line per version (model, version, state,
// labels, the checkpoint's model_version, the error of a failed one), a "*"
// after the default model's name and after each model's default version,
// labels not served yet under their model, and a legend.
std::string ModelsText(const v1::ListModelsResponse& models);

// Protobuf's JSON mapping, indented, field names as in the .proto, default
// values included; ends with a newline.
std::string MessageJson(const google::protobuf::Message& message);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_MODEL_INFO_TEXT_H_
