#include "server/http/http_export.h"

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "motion/export/export_bundle.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "motion/export/file_stem.h"
#include "server/core/call_record.h"
#include "server/core/generate_call.h"
#include "server/http/http_request.h"
#include "server/ops/metrics.h"

namespace mugl::server {

absl::StatusOr<ExportQuery> ReadExportQuery(const HttpRequest& req) {
  ExportQuery query;
  if (!req.has_param("format")) {
    return absl::InvalidArgumentError(
        "format: give ?format=json, npz, bvh, html, gltf, glb or smplx");
  }
  absl::StatusOr<ExportFormat> format = ParseExportFormat(req.param("format"));
  if (!format.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("format: ", format.status().message()));
  }
  query.format = *format;
  if (req.has_param("up")) {
    const std::string up = req.param("up");
    if (up == "z") {
      query.smplx_up = SmplxUpAxis::kZ;
    } else if (up == "y") {
      query.smplx_up = SmplxUpAxis::kY;
    } else {
      return absl::InvalidArgumentError(absl::StrCat(
          "up: \"", up, "\" is not an up axis; give z (AMASS) or y (SMPL-X)"));
    }
    if (query.format != ExportFormat::kSmplx) {
      return absl::InvalidArgumentError("up: only format=smplx has an up axis");
    }
  }
  if (req.has_param("index")) {
    const std::string text = req.param("index");
    if (!absl::SimpleAtoi(text, &query.index) || query.index < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "index: \"", text, "\" is not a motion index (0, 1, ...)"));
    }
  }
  return query;
}

HttpResponse DownloadResponse(ExportFile file) {
  HttpResponse response;
  response.status = 200;
  response.set_header("Content-Disposition",
                      absl::StrCat("attachment; filename=\"", file.name, "\""));
  response.set_header("Cache-Control", "no-store");
  response.content_type = file.media_type;
  response.body = std::move(file.bytes);
  return response;
}

namespace {

// The one download for the collected motions: the last one alone
// (`only_last`) or all of them, in `format`.
absl::StatusOr<ExportFile> ExportCollected(std::vector<Motion> motions,
                                           bool only_last,
                                           const ExportQuery& query,
                                           const LoadedModel& model) {
  std::vector<Motion> chosen;
  if (only_last) {
    chosen.push_back(std::move(motions.back()));
  } else {
    chosen = std::move(motions);
  }
  absl::StatusOr<ExportContext> context =
      ExportContextFromManifest(model.manifest());
  if (!context.ok()) return context.status();
  context->smplx_up = query.smplx_up;
  absl::StatusOr<std::vector<ExportFile>> files =
      RenderExportFiles(chosen, query.format, *context);
  if (!files.ok()) return files.status();
  return BundleExportFiles(*std::move(files),
                           ArchiveFileStem(chosen, *context));
}

// The export's side of its GenerateCall: collects the motions (each
// "written" at once), then renders the files on the render pool and answers.
class ExportCollector final
    : public CallTransport,
      public std::enable_shared_from_this<ExportCollector> {
 public:
  ExportCollector(const ServingDependencies& deps, BlockingRunner render_pool,
                  std::shared_ptr<HttpExchange> exchange, ExportQuery query)
      : render_pool_(std::move(render_pool)),
        exchange_(std::move(exchange)),
        query_(query),
        call_(GenerateCall::Create(deps, kHttpProtocol, "Export", this)) {}

  void Start(const HttpGenerateRequest& request) {
    self_ = shared_from_this();
    if (request.deadline != absl::InfiniteFuture()) {
      // As for a stream: the deadline also ends a call whose batch runs.
      std::weak_ptr<ExportCollector> weak = self_;
      exchange_->OnDeadline(request.deadline, [weak] {
        if (auto me = weak.lock()) me->call_->DeadlinePassed();
      });
    }
    call_->Start(request.request, request.deadline,
                 query_.index >= 0 ? static_cast<int>(query_.index + 1) : 0);
  }

  bool StartWrite(const GenerateCall& call, const Motion& motion,
                  bool last) override {
    motions_.push_back(motion);
    if (!last) return true;
    auto me = shared_from_this();
    const LoadedModel* model = &call.model();
    render_pool_([me, model] {
      absl::StatusOr<ExportFile> file = ExportCollected(
          std::move(me->motions_), me->query_.index >= 0, me->query_, *model);
      std::optional<absl::StatusCode> failed;
      if (!file.ok()) {
        failed = file.status().code();
        me->exchange_->Respond(HttpErrorResponse(file.status()));
      } else {
        me->exchange_->Respond(DownloadResponse(*std::move(file)));
      }
      me->Done(failed);
    });
    return true;
  }

  void Finish(const GenerateCall&, const absl::Status& status) override {
    exchange_->Respond(HttpErrorResponse(status));
    Done();
  }

  void Cancel() override { exchange_->Abort(); }
  std::string peer() const override { return exchange_->request().peer; }

 private:
  void Done(std::optional<absl::StatusCode> failed = std::nullopt) {
    call_->Done(failed);
    self_.reset();
  }

  const BlockingRunner render_pool_;
  const std::shared_ptr<HttpExchange> exchange_;
  const ExportQuery query_;
  const std::shared_ptr<GenerateCall> call_;
  std::shared_ptr<ExportCollector> self_;  // until Done
  std::vector<Motion> motions_;            // one writer at a time
};

}  // namespace

void HandleExport(const ServingDependencies& deps,
                  const BlockingRunner& render_pool,
                  std::shared_ptr<HttpExchange> exchange) {
  const HttpRequest& req = exchange->request();
  const absl::Time now = absl::Now();
  absl::StatusOr<ExportQuery> query = ReadExportQuery(req);
  if (!query.ok()) {
    exchange->Respond(HttpErrorResponse(query.status()));
    RecordCall(deps.metrics, kHttpProtocol, "Export", query.status().code(),
               now);
    return;
  }
  HttpResponse error;
  absl::StatusOr<HttpGenerateRequest> parsed =
      ReadGenerateRequest(req, now, &error);
  if (!parsed.ok()) {
    exchange->Respond(std::move(error));
    RecordCall(deps.metrics, kHttpProtocol, "Export", parsed.status().code(),
               now);
    return;
  }
  if (query->index >= 0 && query->index >= parsed->request.count()) {
    const absl::Status status = absl::InvalidArgumentError(
        absl::StrCat("index: ", query->index, " is not below count ",
                     parsed->request.count()));
    exchange->Respond(HttpErrorResponse(status));
    RecordCall(deps.metrics, kHttpProtocol, "Export", status.code(), now);
    return;
  }
  auto collector = std::make_shared<ExportCollector>(
      deps, render_pool, std::move(exchange), *query);
  collector->Start(*parsed);
}

}  // namespace mugl::server
