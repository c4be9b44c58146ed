#include "server/http_listener.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <chrono>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "motion/http_status_codes.h"
#include "server/http_status.h"

namespace mugl::server {
namespace {

struct HostPort {
  std::string host;
  int port = 0;
};

absl::StatusOr<HostPort> ParseHostPort(const std::string& name,
                                       const std::string& address) {
  const size_t colon = address.rfind(':');
  HostPort parsed;
  if (colon == std::string::npos ||
      !absl::SimpleAtoi(address.substr(colon + 1), &parsed.port) ||
      parsed.port < 0 || parsed.port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": \"", address, "\" is not host:port"));
  }
  parsed.host = address.substr(0, colon);
  if (parsed.host.size() >= 2 && parsed.host.front() == '[' &&
      parsed.host.back() == ']') {
    parsed.host = parsed.host.substr(1, parsed.host.size() - 2);
  }
  if (parsed.host.empty()) parsed.host = "0.0.0.0";
  in6_addr scratch;
  if (::inet_pton(AF_INET, parsed.host.c_str(), &scratch) != 1 &&
      ::inet_pton(AF_INET6, parsed.host.c_str(), &scratch) != 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": host \"", parsed.host, "\" is not an IPv4 or IPv6 address"));
  }
  return parsed;
}

void SetTimeout(absl::Duration timeout,
                const std::function<void(time_t, time_t)>& set) {
  const int64_t micros = absl::ToInt64Microseconds(timeout);
  set(static_cast<time_t>(micros / 1000000),
      static_cast<time_t>(micros % 1000000));
}

void SetError(httplib::Response& res, int http_status,
              const std::string& message) {
  res.status = http_status;
  res.set_content(ErrorObjectJson(CodeForHttpStatus(http_status), message),
                  "application/json");
}

}  // namespace

absl::StatusOr<std::unique_ptr<HttpListener>> HttpListener::Start(
    const HttpListenerOptions& options,
    const std::function<void(httplib::Server&)>& install_routes) {
  absl::StatusOr<HostPort> bind_to =
      ParseHostPort(options.name, options.address);
  if (!bind_to.ok()) return bind_to.status();
  if (options.threads < 1 || options.keep_alive_max_requests < 1 ||
      options.max_header_count < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(options.name,
                     ": threads, keep-alive requests and header count must "
                     "be >= 1"));
  }
  const bool tls = !options.tls_cert_path.empty();
  std::unique_ptr<httplib::Server> server;
  if (tls) {
    server = std::make_unique<httplib::SSLServer>(options.tls_cert_path.c_str(),
                                                  options.tls_key_path.c_str());
  } else {
    server = std::make_unique<httplib::Server>();
  }
  if (!server->is_valid()) {
    return absl::UnavailableError(absl::StrCat(
        options.name, ": cannot load the TLS certificate \"",
        options.tls_cert_path, "\" and key \"", options.tls_key_path, "\""));
  }
  const int threads = options.threads;
  server->new_task_queue = [threads] {
    return new httplib::ThreadPool(static_cast<size_t>(threads));
  };
  SetTimeout(options.read_timeout,
             [&](time_t s, time_t us) { server->set_read_timeout(s, us); });
  SetTimeout(options.write_timeout,
             [&](time_t s, time_t us) { server->set_write_timeout(s, us); });
  server->set_keep_alive_timeout(static_cast<time_t>(
      std::max<int64_t>(1, absl::ToInt64Seconds(options.keep_alive_timeout))));
  server->set_keep_alive_max_count(
      static_cast<size_t>(options.keep_alive_max_requests));
  server->set_payload_max_length(options.max_body_bytes);
  server->set_tcp_nodelay(true);

  const int max_header_count = options.max_header_count;
  const size_t max_body_bytes = options.max_body_bytes;
  server->set_pre_routing_handler(
      [max_header_count](const httplib::Request& req, httplib::Response& res) {
        if (req.headers.size() > static_cast<size_t>(max_header_count)) {
          SetError(res, 431,
                   absl::StrCat("headers: ", req.headers.size(),
                                " header fields; at most ", max_header_count));
          return httplib::Server::HandlerResponse::Handled;
        }
        return httplib::Server::HandlerResponse::Unhandled;
      });
  // Errors the library answers itself come without a body: give them the
  // JSON error object. Responses of the routes keep theirs.
  server->set_error_handler(httplib::Server::HandlerWithResponse(
      [max_body_bytes](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty() || res.content_provider_) {
          return httplib::Server::HandlerResponse::Unhandled;
        }
        std::string message;
        switch (res.status) {
          case 404:
            message =
                absl::StrCat("no such endpoint: ", req.method, " ", req.path);
            break;
          case 405:
            message = absl::StrCat("method ", req.method, " not allowed here");
            break;
          case 413:
            message =
                absl::StrCat("body: larger than ", max_body_bytes, " bytes");
            break;
          case 414:
            message = "request line too long";
            break;
          default:
            message =
                absl::StrCat("the request was refused (HTTP ", res.status, ")");
        }
        SetError(res, res.status, message);
        return httplib::Server::HandlerResponse::Handled;
      }));
  server->set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
        SetError(res, 500, "internal error while handling the request");
      });
  install_routes(*server);

  const int port =
      bind_to->port == 0
          ? server->bind_to_any_port(bind_to->host)
          : (server->bind_to_port(bind_to->host, bind_to->port) ? bind_to->port
                                                                : -1);
  if (port <= 0) {
    return absl::UnavailableError(absl::StrCat(
        options.name, ": cannot listen on \"", options.address, "\""));
  }
  std::unique_ptr<HttpListener> listener(
      new HttpListener(std::move(server), port, tls));
  {
    absl::MutexLock lock(&listener->stop_mu_);
    httplib::Server* raw = listener->server_.get();
    listener->thread_ = std::thread([raw] { raw->listen_after_bind(); });
  }
  // stop() is a no-op until the loop runs: wait for it (briefly), so that a
  // Stop right after Start is not lost.
  const absl::Time until = absl::Now() + absl::Seconds(10);
  while (!listener->server_->is_running() && absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(1));
  }
  return listener;
}

HttpListener::HttpListener(std::unique_ptr<httplib::Server> server, int port,
                           bool tls)
    : server_(std::move(server)), port_(port), tls_(tls) {}

HttpListener::~HttpListener() { Stop(); }

void HttpListener::Stop() {
  absl::MutexLock lock(&stop_mu_);
  if (!thread_.joinable()) return;
  server_->stop();
  thread_.join();
}

}  // namespace mugl::server
