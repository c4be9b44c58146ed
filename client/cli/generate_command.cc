#include "client/cli/generate_command.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/cli/exit_code.h"
#include "client/cli/motion_conversion.h"
#include "client/cli/progress_bar.h"
#include "client/export/export_format.h"
#include "client/export/exporter.h"
#include "motion/class_lookup.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::client {
namespace {

constexpr int kSuggestions = 3;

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

int Fail(std::ostream& err, ExitCode code, absl::string_view message) {
  err << "mugl-client: " << message << "\n";
  return code;
}

int FailCall(std::ostream& err, absl::string_view call,
             absl::string_view target, const grpc::Status& status) {
  return Fail(err, ExitCodeFor(status.error_code()),
              DescribeFailure(call, target, status));
}

}  // namespace

int RunGenerate(const ClientOptions& client, const GenerateOptions& options,
                std::ostream& out, std::ostream& err) {
  absl::StatusOr<ExportFormat> format = ParseExportFormat(options.format);
  if (!format.ok()) {
    return Fail(err, kExitUsage,
                absl::StrCat("--format: ", format.status().message()));
  }
  if (*format == ExportFormat::kBvh && options.no_rotations) {
    return Fail(err, kExitUsage,
                "--no-rotations: BVH files are made of rotations; leave it "
                "out with --format bvh");
  }
  if (options.class_text.empty()) {
    return Fail(err, kExitUsage, "--class: give a class id or name");
  }
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(client.main);
  if (!channel.ok()) {
    return Fail(err, kExitUsage, channel.status().message());
  }
  const std::string& target = client.main.target;
  auto stub = v1::MotionGenerator::NewStub(*channel);
  CallOptions call = client.call;
  call.token.clear();  // the admin token is for the admin service only

  // 1. The model: classes and skeleton.
  v1::ModelInfo info;
  {
    grpc::ClientContext context;
    ConfigureContext(call, &context);
    grpc::Status status =
        stub->GetModelInfo(&context, v1::GetModelInfoRequest(), &info);
    if (!status.ok()) return FailCall(err, "GetModelInfo", target, status);
  }
  std::vector<std::string> names;
  for (const v1::Action& action : info.actions())
    names.push_back(action.name());
  ClassLookup classes(std::move(names));

  v1::GenerateRequest request;
  const std::string class_text(absl::StripAsciiWhitespace(options.class_text));
  absl::StatusOr<int> class_id = classes.Resolve(class_text, "--class");
  std::optional<std::string> local_refusal;
  if (class_id.ok()) {
    request.set_class_id(*class_id);
  } else {
    // Say what we know, then let the server have the last word.
    local_refusal = UnknownClassMessage(classes, class_text, class_id.status());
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

  // 2. The motions.
  std::vector<Motion> motions;
  std::string motions_version;
  grpc::Status status;
  {
    grpc::ClientContext context;
    ConfigureContext(call, &context);
    ProgressBar bar(stderr, options.progress && isatty(STDERR_FILENO) != 0,
                    options.count, "motions");
    std::unique_ptr<grpc::ClientReader<v1::Motion>> reader =
        stub->Generate(&context, request);
    v1::Motion message;
    std::optional<std::string> bad_message;
    while (reader->Read(&message)) {
      absl::StatusOr<Motion> motion = MotionFromProto(message);
      if (!motion.ok()) {
        bad_message = std::string(motion.status().message());
      } else if (message.index() != static_cast<int64_t>(motions.size())) {
        bad_message =
            absl::StrCat("motion ", message.index(), " arrived where ",
                         motions.size(), " was due");
      } else if (!motions.empty() &&
                 message.model_version() != motions_version) {
        bad_message = "the motions of one call came from two models";
      }
      if (bad_message.has_value()) {
        context.TryCancel();
        break;
      }
      motions_version = message.model_version();
      motions.push_back(*std::move(motion));
      bar.Update(static_cast<int>(motions.size()));
    }
    status = reader->Finish();
    bar.Finish();
    if (bad_message.has_value()) {
      return Fail(err, kExitOther,
                  absl::StrCat("the server sent a motion this client cannot "
                               "use: ",
                               *bad_message));
    }
  }
  if (!status.ok()) {
    if (local_refusal.has_value()) {
      err << "mugl-client: " << *local_refusal << "\n";
      err << "mugl-client: the server says: " << status.error_message() << "\n";
      return ExitCodeFor(status.error_code());
    }
    std::string what = DescribeFailure("Generate", target, status);
    if (!motions.empty()) {
      absl::StrAppend(&what, " (after ", motions.size(), " of ", options.count,
                      " motions; nothing was written)");
    }
    return Fail(err, ExitCodeFor(status.error_code()), what);
  }
  if (static_cast<int>(motions.size()) != options.count) {
    return Fail(
        err, kExitOther,
        absl::StrCat("the server ended the call after ", motions.size(), " of ",
                     options.count, " motions; nothing was written"));
  }

  // 3. The files. A checkpoint swapped in between the two calls gives
  // motions of another model: describe that one instead.
  if (motions_version != info.model_version()) {
    grpc::ClientContext context;
    ConfigureContext(call, &context);
    v1::ModelInfo again;
    grpc::Status again_status =
        stub->GetModelInfo(&context, v1::GetModelInfoRequest(), &again);
    if (!again_status.ok()) {
      return FailCall(err, "GetModelInfo", target, again_status);
    }
    if (again.model_version() != motions_version) {
      return Fail(err, kExitOther,
                  "the server changed models during the call; try again");
    }
    info = std::move(again);
  }
  absl::StatusOr<ExportContext> context = ExportContextFromModelInfo(info);
  if (!context.ok()) {
    return Fail(err, kExitOther,
                absl::StrCat("the server's description of its model is "
                             "unusable: ",
                             context.status().message()));
  }
  if (options.seed == 0) {
    err << "mugl-client: the server picked seed " << motions.front().seed
        << " (pass --seed " << motions.front().seed << " to repeat)\n";
  }
  absl::StatusOr<std::vector<std::string>> written =
      ExportMotions(motions, *format, options.out_dir, *context);
  if (!written.ok()) {
    return Fail(
        err, kExitOther,
        absl::StrCat("cannot write the files: ", written.status().message()));
  }
  for (const std::string& path : *written) out << path << "\n";
  return kExitOk;
}

}  // namespace mugl::client
