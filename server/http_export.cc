#include "server/http_export.h"

#include <memory>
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
#include "server/http_motion_stream.h"
#include "server/http_request.h"

namespace mugl::server {
namespace {

// The format and motion index the query asks for; index -1: all motions.
struct ExportQuery {
  ExportFormat format = ExportFormat::kJson;
  int64_t index = -1;
};

absl::StatusOr<ExportQuery> ReadExportQuery(const httplib::Request& req) {
  ExportQuery query;
  if (!req.has_param("format")) {
    return absl::InvalidArgumentError(
        "format: give ?format=json, npz, bvh, html, gltf or glb");
  }
  absl::StatusOr<ExportFormat> format =
      ParseExportFormat(req.get_param_value("format"));
  if (!format.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("format: ", format.status().message()));
  }
  query.format = *format;
  if (req.has_param("index")) {
    const std::string text = req.get_param_value("index");
    if (!absl::SimpleAtoi(text, &query.index) || query.index < 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "index: \"", text, "\" is not a motion index (0, 1, ...)"));
    }
  }
  return query;
}

// The motions 0..last of `stream`, in order, or why they could not be had.
absl::StatusOr<std::vector<Motion>> Collect(HttpMotionStream& stream,
                                            int64_t last) {
  std::vector<Motion> motions;
  while (static_cast<int64_t>(motions.size()) <= last) {
    HttpMotionStream::Event event = stream.Next();
    switch (event.kind) {
      case HttpMotionStream::Event::Kind::kMotion:
        motions.push_back(std::move(event.motion));
        stream.Consumed();
        break;
      case HttpMotionStream::Event::Kind::kFailure:
        return event.status;
      case HttpMotionStream::Event::Kind::kEnd:
        return motions;
    }
  }
  return motions;
}

// The one download for the collected motions: the last one alone
// (`only_last`) or all of them, in `format`.
absl::StatusOr<ExportFile> ExportCollected(
    absl::StatusOr<std::vector<Motion>> motions, bool only_last,
    ExportFormat format, const LoadedModel& model) {
  if (!motions.ok()) return motions.status();
  std::vector<Motion> chosen;
  if (only_last) {
    chosen.push_back(std::move(motions->back()));
  } else {
    chosen = *std::move(motions);
  }
  absl::StatusOr<ExportContext> context =
      ExportContextFromManifest(model.manifest());
  if (!context.ok()) return context.status();
  absl::StatusOr<std::vector<ExportFile>> files =
      RenderExportFiles(chosen, format, *context);
  if (!files.ok()) return files.status();
  return BundleExportFiles(*std::move(files),
                           ArchiveFileStem(chosen, *context));
}

}  // namespace

void HandleExport(const HttpApiDependencies& deps, const httplib::Request& req,
                  httplib::Response& res) {
  const absl::Time now = absl::Now();
  absl::StatusOr<ExportQuery> query = ReadExportQuery(req);
  if (!query.ok()) {
    SendHttpError(query.status(), res);
    return;
  }
  absl::StatusOr<HttpGenerateRequest> parsed =
      ReadGenerateRequest(req, now, res);
  if (!parsed.ok()) return;  // answered
  if (query->index >= 0 && query->index >= parsed->request.count()) {
    SendHttpError(absl::InvalidArgumentError(absl::StrCat(
                      "index: ", query->index, " is not below count ",
                      parsed->request.count())),
                  res);
    return;
  }
  absl::StatusOr<std::shared_ptr<HttpMotionStream>> stream =
      HttpMotionStream::Start(deps.generate, parsed->request, parsed->deadline,
                              "Export");
  if (!stream.ok()) {  // recorded by Start
    SendHttpError(stream.status(), res);
    return;
  }
  const int64_t last =
      query->index >= 0 ? query->index : (*stream)->request().count - 1;
  absl::StatusOr<ExportFile> file =
      ExportCollected(Collect(**stream, last), query->index >= 0, query->format,
                      (*stream)->model());
  (*stream)->Close(file.ok() ? absl::StatusCode::kOk : file.status().code());
  if (!file.ok()) {
    SendHttpError(file.status(), res);
    return;
  }
  res.status = 200;
  res.set_header("Content-Disposition",
                 absl::StrCat("attachment; filename=\"", file->name, "\""));
  res.set_header("Cache-Control", "no-store");
  res.set_content(std::move(file->bytes), file->media_type);
}

}  // namespace mugl::server
