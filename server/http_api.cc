#include "server/http_api.h"

#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/time/clock.h"
#include "server/http_export.h"
#include "server/http_json.h"
#include "server/http_motion_framing.h"
#include "server/http_motion_stream.h"
#include "server/http_request.h"
#include "server/http_status.h"
#include "server/metrics.h"
#include "server/model_selection.h"
#include "server/playground_page.h"
#include "server/proto_conversion.h"
#include "server/status_util.h"

namespace mugl::server {
namespace {

constexpr char kJson[] = "application/json";

void RecordUnary(const HttpApiDependencies& deps, absl::string_view method,
                 absl::StatusCode code, absl::Time started) {
  if (deps.generate.metrics == nullptr) return;
  deps.generate.metrics->RecordRequest(
      kHttpProtocol, kMotionServiceName, method,
      GrpcCodeName(static_cast<grpc::StatusCode>(code)), absl::Now() - started);
}

// The model version the query's selectors (?model=&model_version=, as the
// request fields) name, or UNAVAILABLE (none loaded, or draining).
absl::StatusOr<std::shared_ptr<const LoadedModel>> ServingModel(
    const HttpApiDependencies& deps, const httplib::Request& req) {
  if (deps.generate.admission->draining()) {
    return absl::UnavailableError("the server is draining; retry elsewhere");
  }
  return SelectModel(*deps.generate.registry, req.get_param_value("model"),
                     req.get_param_value("model_version"));
}

// Answers a GET with the message `fill` builds (or the error it returns) as
// JSON, and records the call as `method`.
template <typename Message, typename Fill>
void ServeMessage(const HttpApiDependencies& deps, absl::string_view method,
                  Fill fill, httplib::Response& res) {
  const absl::Time started = absl::Now();
  Message message;
  absl::Status status = fill(&message);
  std::string body;
  if (status.ok()) status = PrintJson(message, &body);
  if (status.ok()) {
    res.status = 200;
    res.set_content(body, kJson);
  } else {
    SendHttpError(status, res);
  }
  RecordUnary(deps, method, status.code(), started);
}

// Answers a GET of a message built from the selected model version.
template <typename Message, typename Fill>
void ServeModelMessage(const HttpApiDependencies& deps,
                       absl::string_view method, Fill fill,
                       const httplib::Request& req, httplib::Response& res) {
  ServeMessage<Message>(
      deps, method,
      [&](Message* message) {
        absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
            ServingModel(deps, req);
        if (model.ok()) fill(**model, message);
        return model.status();
      },
      res);
}

// What a streaming response carries from the handler into the library's
// content provider and releaser (which may copy their std::functions).
struct GenerateResponse {
  std::shared_ptr<HttpMotionStream> stream;
  MotionFraming framing = MotionFraming::kNdjson;
  std::optional<HttpMotionStream::Event> pending;  // the first motion
  absl::StatusCode outcome = absl::StatusCode::kCancelled;
  v1::Motion message;
  std::string frame;
};

// Writes the next motion, or the end, or the error frame. Returns false to
// drop the connection (the client is gone, or stopped reading).
bool WriteNextFrame(GenerateResponse& response, httplib::DataSink& sink) {
  HttpMotionStream::Event event;
  if (response.pending.has_value()) {
    event = std::move(*response.pending);
    response.pending.reset();
  } else {
    event = response.stream->Next();
  }
  response.frame.clear();
  HttpMotionStream& stream = *response.stream;
  switch (event.kind) {
    case HttpMotionStream::Event::Kind::kMotion: {
      MotionToProto(event.motion, stream.model(), stream.request().viewpoint,
                    stream.request().options, &response.message);
      absl::Status status = AppendMotionFrame(
          response.framing, response.message, &response.frame);
      if (!status.ok()) {
        response.frame.clear();
        AppendErrorFrame(response.framing, status, &response.frame);
        response.outcome = status.code();
        const bool written =
            sink.write(response.frame.data(), response.frame.size());
        if (written) sink.done();
        return written;
      }
      if (event.last) AppendEndFrame(response.framing, &response.frame);
      if (!sink.write(response.frame.data(), response.frame.size())) {
        response.outcome = absl::StatusCode::kCancelled;
        return false;
      }
      stream.Consumed();
      if (event.last) {
        response.outcome = absl::StatusCode::kOk;
        sink.done();
      }
      return true;
    }
    case HttpMotionStream::Event::Kind::kEnd:
      response.outcome = absl::StatusCode::kOk;
      sink.done();
      return true;
    case HttpMotionStream::Event::Kind::kFailure:
      response.outcome = event.status.code();
      if (event.status.code() == absl::StatusCode::kResourceExhausted) {
        return false;  // the reader stalled: it would not read an error frame
      }
      AppendErrorFrame(response.framing, event.status, &response.frame);
      if (!sink.write(response.frame.data(), response.frame.size())) {
        return false;
      }
      sink.done();
      return true;
  }
  return false;
}

void HandleGenerate(const HttpApiDependencies& deps,
                    const httplib::Request& req, httplib::Response& res) {
  const absl::Time now = absl::Now();
  absl::StatusOr<HttpGenerateRequest> parsed =
      ReadGenerateRequest(req, now, res);
  if (!parsed.ok()) {  // answered
    RecordUnary(deps, "Generate", parsed.status().code(), now);
    return;
  }
  absl::StatusOr<std::shared_ptr<HttpMotionStream>> stream =
      HttpMotionStream::Start(deps.generate, parsed->request, parsed->deadline);
  if (!stream.ok()) {  // recorded by Start
    SendHttpError(stream.status(), res);
    return;
  }
  // Wait for the first motion, so that a failure before it is an HTTP status.
  HttpMotionStream::Event first = (*stream)->Next();
  if (first.kind == HttpMotionStream::Event::Kind::kFailure) {
    (*stream)->Close(first.status.code());
    SendHttpError(first.status, res);
    return;
  }
  auto response = std::make_shared<GenerateResponse>();
  response->stream = *std::move(stream);
  response->framing = MotionFramingForAccept(req.get_header_value("Accept"));
  response->pending = std::move(first);
  res.status = 200;
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_chunked_content_provider(
      std::string(MotionFramingContentType(response->framing)),
      [response](size_t, httplib::DataSink& sink) {
        return WriteNextFrame(*response, sink);
      },
      [response](bool) { response->stream->Close(response->outcome); });
}

void SendStatusJson(int http_status, absl::string_view status,
                    httplib::Response& res) {
  res.status = http_status;
  res.set_content(absl::StrCat("{\"status\":\"", status, "\"}"), kJson);
}

}  // namespace

void InstallHttpApi(const HttpApiDependencies& deps, httplib::Server& server) {
  server.Post("/v1/motions:generate",
              [deps](const httplib::Request& req, httplib::Response& res) {
                HandleGenerate(deps, req, res);
              });
  server.Post("/v1/motions:export",
              [deps](const httplib::Request& req, httplib::Response& res) {
                HandleExport(deps, req, res);
              });
  server.Get("/v1/actions",
             [deps](const httplib::Request& req, httplib::Response& res) {
               ServeModelMessage<v1::ListActionsResponse>(
                   deps, "ListActions", &ActionsToProto, req, res);
             });
  const ModelRegistry* registry = deps.generate.registry;
  server.Get("/v1/model", [deps, registry](const httplib::Request& req,
                                           httplib::Response& res) {
    ServeModelMessage<v1::ModelInfo>(
        deps, "GetModelInfo",
        [registry](const LoadedModel& model, v1::ModelInfo* out) {
          ModelInfoToProto(model, registry->LabelsOf(model), out);
        },
        req, res);
  });
  server.Get("/v1/models",
             [deps](const httplib::Request&, httplib::Response& res) {
               ServeMessage<v1::ListModelsResponse>(
                   deps, "ListModels",
                   [&deps](v1::ListModelsResponse* message) {
                     if (deps.generate.admission->draining()) {
                       return absl::UnavailableError(
                           "the server is draining; retry elsewhere");
                     }
                     ModelsToProto(deps.generate.registry->Snapshot(), message);
                     return absl::OkStatus();
                   },
                   res);
             });
  server.Get("/", [](const httplib::Request&, httplib::Response& res) {
    const absl::string_view page = PlaygroundPage();
    res.status = 200;
    res.set_header("Cache-Control", "no-cache");
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_content(page.data(), page.size(), "text/html; charset=utf-8");
  });
  server.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    SendStatusJson(200, "live", res);
  });
  server.Get("/readyz",
             [deps](const httplib::Request& req, httplib::Response& res) {
               absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
                   ServingModel(deps, req);
               if (model.ok()) {
                 SendStatusJson(200, "ready", res);
               } else {
                 SendHttpError(model.status(), res);
               }
             });
}

}  // namespace mugl::server
