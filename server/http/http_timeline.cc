#include "server/http/http_timeline.h"

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "motion/export/export_bundle.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/file_stem.h"
#include "motion/export/timeline_files.h"
#include "server/core/call_record.h"
#include "server/core/timeline_call.h"
#include "server/core/timeline_parts.h"
#include "server/http/http_json.h"
#include "server/http/http_request.h"

namespace mugl::server {
namespace {

// The timeline as one JSON document: the TimelinePart of every frame, its
// motion printed by the fast motion printer.
absl::StatusOr<HttpResponse> TimelineJson(const Timeline& timeline,
                                          const TimelineJob& job) {
  std::vector<v1::TimelinePart> parts =
      TimelineToParts(timeline, job, timeline.motion.num_frames + 1);
  v1::TimelinePart& part = parts.front();
  v1::Motion motion = std::move(*part.mutable_motion());
  part.clear_motion();
  std::string body;
  absl::Status status = PrintJson(part, &body);
  if (!status.ok()) return status;
  if (body.empty() || body.back() != '}') {
    return absl::InternalError("timeline JSON: unexpected printer output");
  }
  body.pop_back();
  body.append(body.size() > 1 ? ",\"motion\":" : "\"motion\":");
  status = AppendMotionJson(motion, &body);
  if (!status.ok()) return status;
  body.push_back('}');
  HttpResponse response;
  response.content_type = "application/json";
  response.body = std::move(body);
  return response;
}

// The timeline's motion in an export format, named "timeline_seed<seed>".
absl::StatusOr<HttpResponse> TimelineDownload(const Timeline& timeline,
                                              const TimelineJob& job,
                                              const ExportQuery& query) {
  absl::StatusOr<ExportContext> context =
      ExportContextFromManifest(job.model->manifest());
  if (!context.ok()) return context.status();
  context->smplx_up = query.smplx_up;
  context->file_stem = TimelineFileStem(job.spec.seed);
  const std::vector<Motion> motions = {timeline.motion};
  absl::StatusOr<std::vector<ExportFile>> files =
      RenderExportFiles(motions, query.format, *context);
  if (!files.ok()) return files.status();
  absl::StatusOr<ExportFile> bundle =
      BundleExportFiles(*std::move(files), context->file_stem);
  if (!bundle.ok()) return bundle.status();
  return DownloadResponse(*std::move(bundle));
}

// The HTTP side of a TimelineCall: answers with the JSON document or the
// download, rendered on the render pool.
class TimelineResponder final
    : public TimelineTransport,
      public std::enable_shared_from_this<TimelineResponder> {
 public:
  TimelineResponder(const ServingDependencies& deps, BlockingRunner render_pool,
                    std::shared_ptr<HttpExchange> exchange,
                    std::optional<ExportQuery> query)
      : render_pool_(std::move(render_pool)),
        exchange_(std::move(exchange)),
        query_(query),
        call_(TimelineCall::Create(deps, kHttpProtocol, "GenerateTimeline",
                                   this)) {}

  void Start(const v1::GenerateTimelineRequest& request, absl::Time deadline) {
    self_ = shared_from_this();
    if (deadline != absl::InfiniteFuture()) {
      std::weak_ptr<TimelineResponder> weak = self_;
      exchange_->OnDeadline(deadline, [weak] {
        if (auto me = weak.lock()) {
          me->call_->ClientCancelled(absl::StatusCode::kDeadlineExceeded);
        }
      });
    }
    call_->Start(request, deadline);
  }

  void Deliver(const TimelineCall& call,
               std::shared_ptr<const Timeline> timeline) override {
    auto me = shared_from_this();
    const TimelineJob* job = &call.job();
    render_pool_([me, job, timeline] {
      absl::StatusOr<HttpResponse> response =
          me->query_.has_value()
              ? TimelineDownload(*timeline, *job, *me->query_)
              : TimelineJson(*timeline, *job);
      std::optional<absl::StatusCode> failed;
      if (!response.ok()) {
        failed = response.status().code();
        me->exchange_->Respond(HttpErrorResponse(response.status()));
      } else {
        me->exchange_->Respond(*std::move(response));
      }
      me->Done(failed);
    });
  }

  void Finish(const TimelineCall&, const absl::Status& status) override {
    exchange_->Respond(HttpErrorResponse(status));
    Done();
  }

 private:
  void Done(std::optional<absl::StatusCode> failed = std::nullopt) {
    call_->Done(failed);
    self_.reset();
  }

  const BlockingRunner render_pool_;
  const std::shared_ptr<HttpExchange> exchange_;
  const std::optional<ExportQuery> query_;
  const std::shared_ptr<TimelineCall> call_;
  std::shared_ptr<TimelineResponder> self_;  // until Done
};

}  // namespace

void HandleTimeline(const ServingDependencies& deps,
                    const BlockingRunner& render_pool,
                    std::shared_ptr<HttpExchange> exchange) {
  const HttpRequest& req = exchange->request();
  const absl::Time now = absl::Now();
  const auto refuse = [&](const absl::Status& status, HttpResponse response) {
    exchange->Respond(std::move(response));
    RecordCall(deps.metrics, kHttpProtocol, "GenerateTimeline", status.code(),
               now);
  };
  std::optional<ExportQuery> query;
  if (req.has_param("format") || req.has_param("up")) {
    absl::StatusOr<ExportQuery> parsed = ReadExportQuery(req);
    if (parsed.ok() && req.has_param("index")) {
      parsed = absl::InvalidArgumentError(
          "index: a timeline is one motion; leave ?index= out");
    }
    if (!parsed.ok()) {
      refuse(parsed.status(), HttpErrorResponse(parsed.status()));
      return;
    }
    query = *parsed;
  }
  v1::GenerateTimelineRequest request;
  absl::Time deadline = absl::InfiniteFuture();
  HttpResponse error;
  absl::Status status = ReadJsonRequest(req, now, &request, &deadline, &error);
  if (!status.ok()) {
    refuse(status, std::move(error));
    return;
  }
  auto responder = std::make_shared<TimelineResponder>(
      deps, render_pool, std::move(exchange), query);
  responder->Start(request, deadline);
}

}  // namespace mugl::server
