#include "client/cli/timeline_command.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "client/cli/class_resolution.h"
#include "client/cli/command_failure.h"
#include "client/cli/exit_code.h"
#include "client/cli/model_selector.h"
#include "client/cli/model_session.h"
#include "client/cli/output_flags.h"
#include "client/cli/timeline_assembly.h"
#include "motion/body/body_model.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/export/timeline_files.h"
#include "motion/status_macros.h"
#include "motion/timeline/segment_text.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::client {
namespace {

// How the user wrote segment i: `--segment "hugging:3s"`.
std::string SegmentFlag(const TimelineOptions& options, int i) {
  return absl::StrCat("--segment \"", options.segments[i], "\"");
}

// 1. The options the server cannot check, and the segments parsed.
struct CheckedOptions {
  ExportFormat format;
  std::vector<SegmentText> segments;
};
absl::StatusOr<CheckedOptions> ValidateOptions(const TimelineOptions& options) {
  CheckedOptions checked;
  MUGL_ASSIGN_OR_RETURN(checked.format, ValidateOutputFlags(options.output));
  if (options.segments.empty()) {
    return UsageFailure(
        "--segment: give at least one, e.g. --segment \"hugging:3s\"");
  }
  for (const std::string& text : options.segments) {
    absl::StatusOr<SegmentText> segment = ParseSegmentText(text);
    if (!segment.ok()) return UsageFailure(segment.status().message());
    checked.segments.push_back(*std::move(segment));
  }
  return checked;
}

// The request, its classes resolved against the model's; the first segment
// that names no class, in plain words (the server has the last word).
struct ResolvedTimeline {
  v1::GenerateTimelineRequest request;
  std::optional<std::string> unknown_class;
};
ResolvedTimeline ResolveRequest(const TimelineOptions& options,
                                const std::vector<SegmentText>& segments,
                                const v1::ModelInfo& info) {
  const ClassLookup classes = ClassesOf(info);
  ResolvedTimeline resolved;
  v1::GenerateTimelineRequest& request = resolved.request;
  for (int i = 0; i < static_cast<int>(segments.size()); ++i) {
    const ResolvedClass resolved_class = ResolveClassText(
        classes, segments[i].class_text, SegmentFlag(options, i));
    v1::TimelineSegment* segment = request.add_segments();
    SetRequestClass(resolved_class, segment);
    segment->set_seconds(segments[i].seconds);
    segment->set_frames(segments[i].frames);
    if (resolved_class.unknown.has_value() &&
        !resolved.unknown_class.has_value()) {
      resolved.unknown_class = resolved_class.unknown;
    }
  }
  request.set_seed(options.seed);
  request.set_viewpoint(options.output.viewpoint);
  request.set_frame(RequestedFrame(options.output));
  request.set_upsample(options.output.upsample);
  request.set_include_rotations(!options.output.no_rotations);
  ApplyModelSelector(options.model, &request);
  return resolved;
}

// The segment a server message starting "segments[N]" is about, or -1.
int SegmentOfMessage(absl::string_view message, int num_segments) {
  if (!absl::ConsumePrefix(&message, "segments[")) return -1;
  const size_t close = message.find(']');
  int index = -1;
  if (close == absl::string_view::npos ||
      !absl::SimpleAtoi(message.substr(0, close), &index) || index < 0 ||
      index >= num_segments) {
    return -1;
  }
  return index;
}

// The failed GenerateTimeline call in plain words.
absl::Status TimelineFailure(const ModelSession& session,
                             const TimelineOptions& options,
                             const ResolvedTimeline& resolved,
                             const grpc::Status& status) {
  const auto code = static_cast<absl::StatusCode>(status.error_code());
  if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
    return ModelCallFailure("GenerateTimeline", session.target,
                            session.selector, status);
  }
  if (resolved.unknown_class.has_value()) {
    return absl::Status(
        code, absl::StrCat(*resolved.unknown_class, "\n", kMessagePrefix,
                           "the server says: ", status.error_message()));
  }
  std::string what =
      DescribeFailure("GenerateTimeline", session.target, status);
  const int segment = SegmentOfMessage(
      status.error_message(), static_cast<int>(options.segments.size()));
  if (segment >= 0) {
    absl::StrAppend(&what, "\n", kMessagePrefix, "(segments[", segment, "] is ",
                    SegmentFlag(options, segment), ")");
  }
  return absl::Status(code, what);
}

// 2. Every part of the timeline, checked and put together. All or nothing.
absl::StatusOr<AssembledTimeline> StreamTimeline(
    const ModelSession& session, const TimelineOptions& options,
    const ResolvedTimeline& resolved) {
  TimelineAssembler assembler;
  absl::Status unusable;
  grpc::Status status;
  {
    grpc::ClientContext context;
    ConfigureContext(session.call, &context);
    std::unique_ptr<grpc::ClientReader<v1::TimelinePart>> reader =
        session.stub->GenerateTimeline(&context, resolved.request);
    v1::TimelinePart part;
    while (reader->Read(&part)) {
      unusable = assembler.Add(part);
      if (!unusable.ok()) {
        context.TryCancel();
        break;
      }
    }
    status = reader->Finish();
  }
  if (!unusable.ok()) {
    return WithExitCode(
        absl::Status(unusable.code(),
                     absl::StrCat("the server sent a timeline part this "
                                  "client cannot use (nothing was written): ",
                                  unusable.message())),
        kExitOther);
  }
  if (!status.ok()) return TimelineFailure(session, options, resolved, status);
  absl::StatusOr<AssembledTimeline> timeline = std::move(assembler).Finish();
  if (!timeline.ok()) return WithExitCode(timeline.status(), kExitOther);
  return timeline;
}

// validate -> connect -> resolve the classes -> stream -> export.
absl::StatusOr<std::vector<std::string>> TimelineFiles(
    const ClientOptions& client, const TimelineOptions& options,
    std::ostream& err) {
  MUGL_ASSIGN_OR_RETURN(const CheckedOptions checked, ValidateOptions(options));
  MUGL_ASSIGN_OR_RETURN(const std::optional<SmplxBodyModel> body_model,
                        ReadBodyModelFlag(options.output));
  MUGL_ASSIGN_OR_RETURN(const ModelSession session,
                        ConnectModelSession(client, options.model));
  MUGL_ASSIGN_OR_RETURN(v1::ModelInfo info,
                        FetchModelInfo(session, session.selector));
  const ResolvedTimeline resolved =
      ResolveRequest(options, checked.segments, info);
  MUGL_ASSIGN_OR_RETURN(const AssembledTimeline timeline,
                        StreamTimeline(session, options, resolved));
  MUGL_ASSIGN_OR_RETURN(
      ExportContext context,
      ExportContextOfStamp(session, std::move(info), timeline.stamp));
  MUGL_RETURN_IF_ERROR(
      ApplyExportFlags(options.output, body_model, &context, err));
  context.file_stem = TimelineFileStem(timeline.motion.seed);
  if (options.seed == 0) {
    const uint64_t seed = timeline.motion.seed;
    err << kMessagePrefix << "the server picked seed " << seed
        << " (pass --seed " << seed << " to repeat)\n";
  }
  if (!options.model.empty()) {
    err << kMessagePrefix << "generated by model " << timeline.stamp.model
        << " version " << timeline.stamp.version << " (checkpoint "
        << timeline.stamp.model_version << ")\n";
  }
  MUGL_ASSIGN_OR_RETURN(std::vector<std::string> written,
                        WriteExportFiles({timeline.motion}, checked.format,
                                         options.output.out_dir, context));
  absl::StatusOr<std::string> segments = WriteTimelineSegmentsFile(
      options.output.out_dir, timeline.motion, timeline.segments, context);
  if (!segments.ok()) {
    return WithExitCode(absl::Status(segments.status().code(),
                                     absl::StrCat("cannot write the files: ",
                                                  segments.status().message())),
                        kExitOther);
  }
  written.push_back(*std::move(segments));
  return written;
}

}  // namespace

int RunTimeline(const ClientOptions& client, const TimelineOptions& options,
                std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::vector<std::string>> written =
      TimelineFiles(client, options, err);
  if (!written.ok()) return ReportFailure(err, written.status());
  for (const std::string& path : *written) out << path << "\n";
  return kExitOk;
}

}  // namespace mugl::client
