#include "client/cli/model_session.h"

#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "client/cli/channel.h"
#include "client/cli/command_failure.h"
#include "client/cli/exit_code.h"
#include "client/cli/motion_conversion.h"
#include "motion/status_macros.h"

namespace mugl::client {
namespace {

// Whether `info` describes the model version `stamp` names.
bool Describes(const v1::ModelInfo& info, const ModelStamp& stamp) {
  return info.model_version() == stamp.model_version &&
         info.model() == stamp.model && info.version() == stamp.version;
}

// The description of the model version `stamp` names: `info`, or, when a
// checkpoint was swapped in (or another version became the default) between
// the two calls, that of the version the stamp names.
absl::StatusOr<v1::ModelInfo> ModelInfoOfStamp(const ModelSession& session,
                                               v1::ModelInfo info,
                                               const ModelStamp& stamp) {
  if (Describes(info, stamp)) return info;
  ModelSelector selector = session.selector;
  if (stamp.version > 0) {  // the server names versions: ask for that one
    selector.model = stamp.model;
    selector.version = absl::StrCat(stamp.version);
  }
  const absl::Status changed = WithExitCode(
      absl::AbortedError("the server changed models during the call; try "
                         "again"),
      kExitOther);
  absl::StatusOr<v1::ModelInfo> again = FetchModelInfo(session, selector);
  // NotFound: the version that made them is no longer served.
  if (absl::IsNotFound(again.status())) return changed;
  if (!again.ok()) return again.status();
  if (!Describes(*again, stamp)) return changed;
  return again;
}

}  // namespace

ModelStamp StampOf(const v1::Motion& motion) {
  ModelStamp stamp;
  stamp.model_version = motion.model_version();
  stamp.model = motion.model();
  stamp.version = motion.version();
  return stamp;
}

absl::StatusOr<ModelSession> ConnectModelSession(
    const ClientOptions& client, const ModelSelector& selector) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(client.main);
  if (!channel.ok()) return UsageFailure(channel.status().message());
  ModelSession session;
  session.target = client.main.target;
  session.stub = v1::MotionGenerator::NewStub(*channel);
  session.call = client.call;
  session.call.token.clear();  // the admin token is for the admin service only
  session.selector = selector;
  return session;
}

absl::StatusOr<v1::ModelInfo> FetchModelInfo(const ModelSession& session,
                                             const ModelSelector& selector) {
  grpc::ClientContext context;
  ConfigureContext(session.call, &context);
  v1::GetModelInfoRequest request;
  ApplyModelSelector(selector, &request);
  v1::ModelInfo info;
  grpc::Status status = session.stub->GetModelInfo(&context, request, &info);
  if (!status.ok()) {
    return ModelCallFailure("GetModelInfo", session.target, selector, status);
  }
  return info;
}

absl::StatusOr<ExportContext> ExportContextOfStamp(const ModelSession& session,
                                                   v1::ModelInfo info,
                                                   const ModelStamp& stamp) {
  MUGL_ASSIGN_OR_RETURN(const v1::ModelInfo model,
                        ModelInfoOfStamp(session, std::move(info), stamp));
  absl::StatusOr<ExportContext> context = ExportContextFromModelInfo(model);
  if (!context.ok()) {
    return WithExitCode(
        absl::Status(context.status().code(),
                     absl::StrCat("the server's description of its model is "
                                  "unusable: ",
                                  context.status().message())),
        kExitOther);
  }
  return context;
}

}  // namespace mugl::client
