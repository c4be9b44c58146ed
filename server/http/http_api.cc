#include "server/http/http_api.h"

#include <boost/asio/post.hpp>
#include <memory>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/time/clock.h"
#include "server/core/call_record.h"
#include "server/http/http_export.h"
#include "server/http/http_generate_stream.h"
#include "server/http/http_json.h"
#include "server/http/http_request.h"
#include "server/http/http_timeline.h"
#include "server/http/playground_page.h"
#include "server/ops/metrics.h"

namespace mugl::server {
namespace {

constexpr char kJson[] = "application/json";

// Answers with the message `fill` builds (or the error it returns) as JSON,
// and records the call as `method`.
template <typename Message, typename Fill>
void ServeMessage(ServerMetrics* metrics, absl::string_view method, Fill fill,
                  HttpExchange& exchange) {
  const absl::Time started = absl::Now();
  Message message;
  absl::Status status = fill(&message);
  std::string body;
  if (status.ok()) status = PrintJson(message, &body);
  if (status.ok()) {
    HttpResponse response;
    response.content_type = kJson;
    response.body = std::move(body);
    exchange.Respond(std::move(response));
  } else {
    exchange.Respond(HttpErrorResponse(status));
  }
  RecordCall(metrics, kHttpProtocol, method, status.code(), started);
}

// The selectors of a query (?model=&model_version=) as a request message.
template <typename Request>
Request SelectorsOf(const HttpRequest& req) {
  Request request;
  request.set_model(req.param("model"));
  request.set_model_version(req.param("model_version"));
  return request;
}

HttpResponse StatusJson(int http_status, absl::string_view status) {
  HttpResponse response;
  response.status = http_status;
  response.content_type = kJson;
  response.body = absl::StrCat("{\"status\":\"", status, "\"}");
  return response;
}

void HandleGenerate(const ServingDependencies& deps,
                    std::shared_ptr<HttpExchange> exchange) {
  const absl::Time now = absl::Now();
  HttpResponse error;
  absl::StatusOr<HttpGenerateRequest> parsed =
      ReadGenerateRequest(exchange->request(), now, &error);
  if (!parsed.ok()) {
    exchange->Respond(std::move(error));
    RecordCall(deps.metrics, kHttpProtocol, "Generate", parsed.status().code(),
               now);
    return;
  }
  HttpGenerateStream::Start(deps, std::move(exchange), *parsed);
}

}  // namespace

HttpApi::HttpApi(const ServingDependencies& deps, int render_threads)
    : deps_(deps),
      unary_(deps),
      render_pool_(static_cast<size_t>(std::max(1, render_threads))) {}

HttpApi::~HttpApi() { render_pool_.join(); }

std::vector<HttpRoute> HttpApi::Routes() {
  std::vector<HttpRoute> routes;
  const ServingDependencies deps = deps_;
  const UnaryCalls* unary = &unary_;
  ServerMetrics* metrics = deps_.metrics;
  boost::asio::thread_pool* pool = &render_pool_;
  const BlockingRunner render = [pool](std::function<void()> task) {
    boost::asio::post(*pool, std::move(task));
  };
  routes.push_back({"POST", "/v1/motions:generate",
                    [deps](std::shared_ptr<HttpExchange> exchange) {
                      HandleGenerate(deps, std::move(exchange));
                    }});
  routes.push_back({"POST", "/v1/motions:export",
                    [deps, render](std::shared_ptr<HttpExchange> exchange) {
                      HandleExport(deps, render, std::move(exchange));
                    }});
  routes.push_back({"POST", "/v1/timelines:generate",
                    [deps, render](std::shared_ptr<HttpExchange> exchange) {
                      HandleTimeline(deps, render, std::move(exchange));
                    }});
  routes.push_back(
      {"GET", "/v1/actions",
       [unary, metrics](std::shared_ptr<HttpExchange> exchange) {
         ServeMessage<v1::ListActionsResponse>(
             metrics, "ListActions",
             [&](v1::ListActionsResponse* out) {
               return unary->ListActions(
                   SelectorsOf<v1::ListActionsRequest>(exchange->request()),
                   out);
             },
             *exchange);
       }});
  routes.push_back(
      {"GET", "/v1/model",
       [unary, metrics](std::shared_ptr<HttpExchange> exchange) {
         ServeMessage<v1::ModelInfo>(
             metrics, "GetModelInfo",
             [&](v1::ModelInfo* out) {
               return unary->GetModelInfo(
                   SelectorsOf<v1::GetModelInfoRequest>(exchange->request()),
                   out);
             },
             *exchange);
       }});
  routes.push_back({"GET", "/v1/models",
                    [unary, metrics](std::shared_ptr<HttpExchange> exchange) {
                      ServeMessage<v1::ListModelsResponse>(
                          metrics, "ListModels",
                          [&](v1::ListModelsResponse* out) {
                            return unary->ListModels(v1::ListModelsRequest(),
                                                     out);
                          },
                          *exchange);
                    }});
  routes.push_back({"GET", "/", [](std::shared_ptr<HttpExchange> exchange) {
                      const absl::string_view page = PlaygroundPage();
                      HttpResponse response;
                      response.content_type = "text/html; charset=utf-8";
                      response.set_header("Cache-Control", "no-cache");
                      response.set_header("X-Content-Type-Options", "nosniff");
                      response.body = std::string(page);
                      exchange->Respond(std::move(response));
                    }});
  routes.push_back(
      {"GET", "/healthz", [](std::shared_ptr<HttpExchange> exchange) {
         exchange->Respond(StatusJson(200, "live"));
       }});
  routes.push_back(
      {"GET", "/readyz", [unary](std::shared_ptr<HttpExchange> exchange) {
         const HttpRequest& req = exchange->request();
         const absl::Status ready =
             unary->Ready(req.param("model"), req.param("model_version"));
         exchange->Respond(ready.ok() ? StatusJson(200, "ready")
                                      : HttpErrorResponse(ready));
       }});
  return routes;
}

}  // namespace mugl::server
