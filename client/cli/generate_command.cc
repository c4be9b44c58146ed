#include "client/cli/generate_command.h"

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/cli/command_failure.h"
#include "client/cli/exit_code.h"
#include "client/cli/model_selector.h"
#include "client/cli/motion_conversion.h"
#include "client/cli/progress_bar.h"
#include "motion/body/body_model.h"
#include "motion/class_lookup.h"
#include "motion/export/export_body.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/export/exporter.h"
#include "motion/motion.h"
#include "motion/status_macros.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::client {
namespace {

constexpr int kSuggestions = 3;

// The generation service of one server, and how to call it.
struct GenerateSession {
  std::string target;
  std::unique_ptr<v1::MotionGenerator::Stub> stub;
  CallOptions call;        // without the admin token
  ModelSelector selector;  // the model version the command asks for
};

// The request for the motions, with what the client knows about its class.
struct ResolvedRequest {
  v1::GenerateRequest request;
  // Set when `--class` names none of the model's classes: why, in plain
  // words. The request then carries the class as given, so the server has
  // the last word; if it refuses too, both are said.
  std::optional<std::string> unknown_class;
};

// The motions of one Generate call, in index order, all from one model
// version: its checkpoint's model_version, and (from a server that serves
// models by name) the model and its integer version.
struct StreamedMotions {
  std::vector<Motion> motions;
  std::string model_version;
  std::string model;
  int64_t version = 0;
};

bool AllDigits(absl::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return absl::ascii_isdigit(c);
  });
}

// Why `text` names no class, in plain words with the closest names.
std::string UnknownClassMessage(const ClassLookup& classes,
                                absl::string_view text,
                                const absl::Status& resolved) {
  if (AllDigits(text)) return std::string(resolved.message());
  std::vector<std::string> closest = classes.Closest(text, kSuggestions);
  std::string message =
      absl::StrCat("--class: no class is called \"", text, "\"");
  if (!closest.empty()) {
    absl::StrAppend(&message, "; did you mean \"",
                    absl::StrJoin(closest, "\", \""), "\"?");
  }
  absl::StrAppend(&message, " (mugl-client actions lists them all)");
  return message;
}

// 1. The options the server cannot check: the export format it gives.
absl::StatusOr<ExportFormat> ValidateOptions(const GenerateOptions& options) {
  absl::StatusOr<ExportFormat> format = ParseExportFormat(options.format);
  if (!format.ok()) {
    return UsageFailure(absl::StrCat("--format: ", format.status().message()));
  }
  if (*format == ExportFormat::kBvh && options.no_rotations) {
    return UsageFailure(
        "--no-rotations: BVH files are made of rotations; leave it out with "
        "--format bvh");
  }
  if ((*format == ExportFormat::kGltf || *format == ExportFormat::kGlb) &&
      options.no_rotations) {
    return UsageFailure(
        "--no-rotations: glTF animations are made of rotations; leave it out "
        "with --format gltf or glb");
  }
  if (options.class_text.empty()) {
    return UsageFailure("--class: give a class id or name");
  }
  if (*format == ExportFormat::kSmplx && options.no_rotations) {
    return UsageFailure(
        "--no-rotations: SMPL-X parameters are rotations; leave it out with "
        "--format smplx");
  }
  if (options.smplx_up != "z" && options.smplx_up != "y") {
    return UsageFailure("--smplx-up: choose z (AMASS) or y (SMPL-X's own)");
  }
  if (!options.body_model.empty() && *format != ExportFormat::kSmplx &&
      *format != ExportFormat::kGltf && *format != ExportFormat::kGlb) {
    return UsageFailure(
        "--body-model: only --format smplx, gltf and glb use a body model");
  }
  if (options.num_betas < 1 || options.num_betas > 300) {
    return UsageFailure("--num-betas: give 1 to 300");
  }
  return *format;
}

// 1b. The user's body model, read before any call so a bad file costs no
// generation (fitted to the server's skeleton once it is known).
absl::StatusOr<std::optional<SmplxBodyModel>> ReadBodyModelOption(
    const GenerateOptions& options) {
  if (options.body_model.empty()) return std::nullopt;
  absl::StatusOr<SmplxBodyModel> model = ReadSmplxBodyModel(options.body_model);
  if (!model.ok()) {
    return UsageFailure(
        absl::StrCat("--body-model: ", model.status().message()));
  }
  return std::optional<SmplxBodyModel>(*std::move(model));
}

// 2. The channel to the generation service (it connects on the first call).
absl::StatusOr<GenerateSession> Connect(const ClientOptions& client,
                                        const GenerateOptions& options) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(client.main);
  if (!channel.ok()) return UsageFailure(channel.status().message());
  GenerateSession session;
  session.target = client.main.target;
  session.stub = v1::MotionGenerator::NewStub(*channel);
  session.call = client.call;
  session.call.token.clear();  // the admin token is for the admin service only
  session.selector = options.model;
  return session;
}

// The model version `selector` picks: its classes and skeleton.
absl::StatusOr<v1::ModelInfo> FetchModelInfo(const GenerateSession& session,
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

// 3. The request, its class resolved against the model's classes.
ResolvedRequest ResolveRequest(const GenerateOptions& options,
                               const v1::ModelInfo& info) {
  std::vector<std::string> names;
  for (const v1::Action& action : info.actions())
    names.push_back(action.name());
  const ClassLookup classes(std::move(names));

  ResolvedRequest resolved;
  v1::GenerateRequest& request = resolved.request;
  const std::string class_text(absl::StripAsciiWhitespace(options.class_text));
  absl::StatusOr<int> class_id = classes.Resolve(class_text, "--class");
  if (class_id.ok()) {
    request.set_class_id(*class_id);
  } else {
    resolved.unknown_class =
        UnknownClassMessage(classes, class_text, class_id.status());
    if (AllDigits(class_text) && class_text.size() < 10) {
      request.set_class_id(std::stoi(class_text));
    } else {
      request.set_class_name(class_text);
    }
  }
  request.set_count(options.count);
  request.set_seed(options.seed);
  request.set_viewpoint(options.viewpoint);
  request.set_frame(options.frame == "y-up" ? v1::COORDINATE_FRAME_Y_UP_CENTERED
                                            : v1::COORDINATE_FRAME_CAMERA);
  request.set_upsample(options.upsample);
  request.set_include_rotations(!options.no_rotations);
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
  if (!received.motions.empty() &&
      (message.model_version() != received.model_version ||
       message.model() != received.model ||
       message.version() != received.version)) {
    return absl::DataLossError("the motions of one call came from two models");
  }
  return absl::OkStatus();
}

// The failed Generate call, after `received` motions, in plain words.
absl::Status GenerateFailure(const GenerateSession& session,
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
absl::StatusOr<StreamedMotions> StreamMotions(const GenerateSession& session,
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
      received.model_version = message.model_version();
      received.model = message.model();
      received.version = message.version();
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

// Whether `info` describes the model version that made `motions`.
bool Describes(const v1::ModelInfo& info, const StreamedMotions& motions) {
  return info.model_version() == motions.model_version &&
         info.model() == motions.model && info.version() == motions.version;
}

// The description of the model that made the motions: `info`, or, when a
// checkpoint was swapped in (or another version became the default) between
// the two calls, that of the version the motions name.
absl::StatusOr<v1::ModelInfo> ModelInfoOfMotions(
    const GenerateSession& session, v1::ModelInfo info,
    const StreamedMotions& motions) {
  if (Describes(info, motions)) return info;
  ModelSelector selector = session.selector;
  if (motions.version > 0) {  // the server names versions: ask for that one
    selector.model = motions.model;
    selector.version = absl::StrCat(motions.version);
  }
  const absl::Status changed = WithExitCode(
      absl::AbortedError("the server changed models during the call; try "
                         "again"),
      kExitOther);
  absl::StatusOr<v1::ModelInfo> again = FetchModelInfo(session, selector);
  // NotFound: the version that made them is no longer served.
  if (absl::IsNotFound(again.status())) return changed;
  if (!again.ok()) return again.status();
  if (!Describes(*again, motions)) return changed;
  return again;
}

// 5. What the exporters need to know about the model that made the motions.
absl::StatusOr<ExportContext> ExportContextOfMotions(
    const GenerateSession& session, v1::ModelInfo info,
    const StreamedMotions& motions) {
  MUGL_ASSIGN_OR_RETURN(const v1::ModelInfo model,
                        ModelInfoOfMotions(session, std::move(info), motions));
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

// The files of `motions` in `out_dir`; the paths written, in order.
absl::StatusOr<std::vector<std::string>> WriteFiles(
    const std::vector<Motion>& motions, ExportFormat format,
    const std::string& out_dir, const ExportContext& context) {
  absl::StatusOr<std::vector<std::string>> written =
      ExportMotions(motions, format, out_dir, context);
  if (!written.ok()) {
    return WithExitCode(absl::Status(written.status().code(),
                                     absl::StrCat("cannot write the files: ",
                                                  written.status().message())),
                        kExitOther);
  }
  return written;
}

// validate -> connect -> resolve the class -> stream -> export. Says on
// `err` which seed the server picked, if it did.
absl::StatusOr<std::vector<std::string>> GenerateFiles(
    const ClientOptions& client, const GenerateOptions& options,
    std::ostream& err) {
  MUGL_ASSIGN_OR_RETURN(const ExportFormat format, ValidateOptions(options));
  MUGL_ASSIGN_OR_RETURN(const std::optional<SmplxBodyModel> body_model,
                        ReadBodyModelOption(options));
  MUGL_ASSIGN_OR_RETURN(const GenerateSession session,
                        Connect(client, options));
  MUGL_ASSIGN_OR_RETURN(v1::ModelInfo info,
                        FetchModelInfo(session, session.selector));
  const ResolvedRequest resolved = ResolveRequest(options, info);
  MUGL_ASSIGN_OR_RETURN(const StreamedMotions streamed,
                        StreamMotions(session, resolved, options.progress));
  MUGL_ASSIGN_OR_RETURN(
      ExportContext context,
      ExportContextOfMotions(session, std::move(info), streamed));
  context.smplx_up =
      options.smplx_up == "y" ? SmplxUpAxis::kY : SmplxUpAxis::kZ;
  if (body_model.has_value()) {
    absl::StatusOr<std::shared_ptr<const BodyShape>> body =
        FitBodyForExport(*body_model, context.skeleton, options.num_betas);
    if (!body.ok()) {
      return UsageFailure(
          absl::StrCat("--body-model: ", body.status().message()));
    }
    context.body = *std::move(body);
    err << kMessagePrefix << DescribeBodyFit(*context.body) << "\n";
  }
  if (options.seed == 0) {
    const uint64_t seed = streamed.motions.front().seed;
    err << kMessagePrefix << "the server picked seed " << seed
        << " (pass --seed " << seed << " to repeat)\n";
  }
  if (!options.model.empty()) {
    err << kMessagePrefix << "generated by model " << streamed.model
        << " version " << streamed.version << " (checkpoint "
        << streamed.model_version << ")\n";
  }
  return WriteFiles(streamed.motions, format, options.out_dir, context);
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
