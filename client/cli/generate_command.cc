#include "client/cli/generate_command.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "client/cli/class_resolution.h"
#include "client/cli/command_failure.h"
#include "client/cli/exit_code.h"
#include "client/cli/model_selector.h"
#include "client/cli/model_session.h"
#include "client/cli/motion_conversion.h"
#include "client/cli/output_flags.h"
#include "client/cli/progress_bar.h"
#include "motion/body/body_model.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/motion.h"
#include "motion/status_macros.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::client {
namespace {

// The request for the motions, with what the client knows about its class.
struct ResolvedRequest {
  v1::GenerateRequest request;
  // Set when `--class` names none of the model's classes: why, in plain
  // words. The request then carries the class as given, so the server has
  // the last word; if it refuses too, both are said.
  std::optional<std::string> unknown_class;
};

// The motions of one Generate call, in index order, all from one model
// version.
struct StreamedMotions {
  std::vector<Motion> motions;
  ModelStamp stamp;
};

// 1. The options the server cannot check: the export format it gives.
absl::StatusOr<ExportFormat> ValidateOptions(const GenerateOptions& options) {
  MUGL_ASSIGN_OR_RETURN(const ExportFormat format,
                        ValidateOutputFlags(options.output));
  if (options.class_text.empty()) {
    return UsageFailure("--class: give a class id or name");
  }
  return format;
}

// 3. The request, its class resolved against the model's classes.
ResolvedRequest ResolveRequest(const GenerateOptions& options,
                               const v1::ModelInfo& info) {
  const ResolvedClass resolved_class =
      ResolveClassText(ClassesOf(info), options.class_text, "--class");
  ResolvedRequest resolved;
  v1::GenerateRequest& request = resolved.request;
  SetRequestClass(resolved_class, &request);
  resolved.unknown_class = resolved_class.unknown;
  request.set_count(options.count);
  request.set_seed(options.seed);
  request.set_viewpoint(options.output.viewpoint);
  request.set_frame(RequestedFrame(options.output));
  request.set_upsample(options.output.upsample);
  request.set_include_rotations(!options.output.no_rotations);
  ApplyModelSelector(options.model, &request);
  return resolved;
}

// Why `message` cannot follow the `received` motions of one call, or OK.
absl::Status CheckNextMotion(const v1::Motion& message,
                             const StreamedMotions& received,
                             const absl::StatusOr<Motion>& motion) {
  if (!motion.ok()) return motion.status();
  if (message.index() != static_cast<int64_t>(received.motions.size())) {
    return absl::DataLossError(
        absl::StrCat("motion ", message.index(), " arrived where ",
                     received.motions.size(), " was due"));
  }
  if (!received.motions.empty() && StampOf(message) != received.stamp) {
    return absl::DataLossError("the motions of one call came from two models");
  }
  return absl::OkStatus();
}

// The failed Generate call, after `received` motions, in plain words.
absl::Status GenerateFailure(const ModelSession& session,
                             const ResolvedRequest& resolved, int received,
                             const grpc::Status& status) {
  const auto code = static_cast<absl::StatusCode>(status.error_code());
  if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
    return ModelCallFailure("Generate", session.target, session.selector,
                            status);
  }
  if (resolved.unknown_class.has_value()) {
    return absl::Status(
        code, absl::StrCat(*resolved.unknown_class, "\n", kMessagePrefix,
                           "the server says: ", status.error_message()));
  }
  std::string what = DescribeFailure("Generate", session.target, status);
  if (received > 0) {
    absl::StrAppend(&what, " (after ", received, " of ",
                    resolved.request.count(), " motions; nothing was written)");
  }
  return absl::Status(code, what);
}

// 4. The motions, streamed, with a progress bar on a terminal when
// `progress`. All or nothing: a call that ends early is a failure.
absl::StatusOr<StreamedMotions> StreamMotions(const ModelSession& session,
                                              const ResolvedRequest& resolved,
                                              bool progress) {
  const int count = resolved.request.count();
  StreamedMotions received;
  absl::Status unusable;
  grpc::Status status;
  {
    grpc::ClientContext context;
    ConfigureContext(session.call, &context);
    ProgressBar bar(stderr, progress && isatty(STDERR_FILENO) != 0, count,
                    "motions");
    std::unique_ptr<grpc::ClientReader<v1::Motion>> reader =
        session.stub->Generate(&context, resolved.request);
    v1::Motion message;
    while (reader->Read(&message)) {
      absl::StatusOr<Motion> motion = MotionFromProto(message);
      unusable = CheckNextMotion(message, received, motion);
      if (!unusable.ok()) {
        context.TryCancel();
        break;
      }
      received.stamp = StampOf(message);
      received.motions.push_back(*std::move(motion));
      bar.Update(static_cast<int>(received.motions.size()));
    }
    status = reader->Finish();
    bar.Finish();
  }
  if (!unusable.ok()) {
    return WithExitCode(
        absl::Status(unusable.code(),
                     absl::StrCat("the server sent a motion this client "
                                  "cannot use: ",
                                  unusable.message())),
        kExitOther);
  }
  const int received_count = static_cast<int>(received.motions.size());
  if (!status.ok()) {
    return GenerateFailure(session, resolved, received_count, status);
  }
  if (received_count != count) {
    return WithExitCode(absl::DataLossError(absl::StrCat(
                            "the server ended the call after ", received_count,
                            " of ", count, " motions; nothing was written")),
                        kExitOther);
  }
  return received;
}

// validate -> connect -> resolve the class -> stream -> export. Says on
// `err` which seed the server picked, if it did.
absl::StatusOr<std::vector<std::string>> GenerateFiles(
    const ClientOptions& client, const GenerateOptions& options,
    std::ostream& err) {
  MUGL_ASSIGN_OR_RETURN(const ExportFormat format, ValidateOptions(options));
  MUGL_ASSIGN_OR_RETURN(const std::optional<SmplxBodyModel> body_model,
                        ReadBodyModelFlag(options.output));
  MUGL_ASSIGN_OR_RETURN(const ModelSession session,
                        ConnectModelSession(client, options.model));
  MUGL_ASSIGN_OR_RETURN(v1::ModelInfo info,
                        FetchModelInfo(session, session.selector));
  const ResolvedRequest resolved = ResolveRequest(options, info);
  MUGL_ASSIGN_OR_RETURN(const StreamedMotions streamed,
                        StreamMotions(session, resolved, options.progress));
  MUGL_ASSIGN_OR_RETURN(
      ExportContext context,
      ExportContextOfStamp(session, std::move(info), streamed.stamp));
  MUGL_RETURN_IF_ERROR(
      ApplyExportFlags(options.output, body_model, &context, err));
  if (options.seed == 0) {
    const uint64_t seed = streamed.motions.front().seed;
    err << kMessagePrefix << "the server picked seed " << seed
        << " (pass --seed " << seed << " to repeat)\n";
  }
  if (!options.model.empty()) {
    err << kMessagePrefix << "generated by model " << streamed.stamp.model
        << " version " << streamed.stamp.version << " (checkpoint "
        << streamed.stamp.model_version << ")\n";
  }
  return WriteExportFiles(streamed.motions, format, options.output.out_dir,
                          context);
}

}  // namespace

int RunGenerate(const ClientOptions& client, const GenerateOptions& options,
                std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::vector<std::string>> written =
      GenerateFiles(client, options, err);
  if (!written.ok()) return ReportFailure(err, written.status());
  for (const std::string& path : *written) out << path << "\n";
  return kExitOk;
}

}  // namespace mugl::client
