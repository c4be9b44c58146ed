// The generation service of one server as a command talks to it: the
// channel and stub, the call options (without the admin token), and the
// model version --model / --model-version select; fetching that version's
// ModelInfo; and the ExportContext of the version that actually made a
// call's motions (a checkpoint may be swapped in between the two calls).
// Shared by the generate and timeline commands.
//
// Who may call it: the client's commands, on one thread. A ModelSession is
// not synchronised; the functions keep no state.
#ifndef MUGL_CLIENT_CLI_MODEL_SESSION_H_
#define MUGL_CLIENT_CLI_MODEL_SESSION_H_

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "client/cli/call_options.h"
#include "client/cli/client_options.h"
#include "client/cli/model_selector.h"
#include "motion/export/export_context.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::client {

struct ModelSession {
  std::string target;
  std::unique_ptr<v1::MotionGenerator::Stub> stub;
  CallOptions call;        // without the admin token
  ModelSelector selector;  // the model version the command asks for
};

// Which model version made a call's motions (Motion.model_version, .model,
// .version; the latter two from a server that serves models by name).
struct ModelStamp {
  std::string model_version;
  std::string model;
  int64_t version = 0;

  bool operator==(const ModelStamp& other) const {
    return model_version == other.model_version && model == other.model &&
           version == other.version;
  }
  bool operator!=(const ModelStamp& other) const { return !(*this == other); }
};

// The stamp of one message.
ModelStamp StampOf(const v1::Motion& motion);

// The channel to client.main (it connects on the first call). A usage
// failure for a bad target or CA file.
absl::StatusOr<ModelSession> ConnectModelSession(const ClientOptions& client,
                                                 const ModelSelector& selector);

// The model version `selector` picks: its classes and skeleton. A failure as
// ModelCallFailure("GetModelInfo", ...).
absl::StatusOr<v1::ModelInfo> FetchModelInfo(const ModelSession& session,
                                             const ModelSelector& selector);

// What the exporters need to know about the model version `stamp` names:
// from `info` when it describes it, else fetched again (that version, or the
// session's selection). Aborted (exit 1) when the server changed models
// during the call and the version that made the motions is gone; exit 1 when
// the server's description is unusable.
absl::StatusOr<ExportContext> ExportContextOfStamp(const ModelSession& session,
                                                   v1::ModelInfo info,
                                                   const ModelStamp& stamp);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_MODEL_SESSION_H_
