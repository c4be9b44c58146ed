// An event-driven HTTP/1.1 server on Boost.Beast over Boost.Asio: a few I/O
// threads serve every connection (no thread per connection), so slow or idle
// clients cost a socket and a few kilobytes, never a thread. Per connection:
//   - the request's head and body must arrive within request_timeout of its
//     first byte (of the accept, for a connection's first request), whatever
//     the client trickles: else 408 and close;
//   - between keep-alive requests, idle_timeout: then the connection closes;
//   - beyond max_connections open connections, a new one gets 503 with the
//     JSON error object and is closed;
//   - a body larger than max_body_bytes is refused with 413 as soon as its
//     head says so, a head over max_header_bytes or with more than
//     max_header_count fields with 431, a malformed request with 400;
//   - one write in flight; a write that makes no progress for write_timeout
//     (the reader stopped reading) closes the connection;
//   - a response that closes the connection shuts its sending side first and
//     reads what the client still sends for a moment, so the client reads
//     the whole answer instead of a reset.
// TLS (both files set) through Asio's OpenSSL stream. The listen backlog is
// SOMAXCONN. Errors the server answers itself carry http_status.h's JSON
// error object.
//
// Handlers run on an I/O thread and must not block: they answer at once
// (HttpExchange::Respond) or later from any thread, or stream a chunked body
// (StartStream, WriteChunk), and hear of a client that leaves mid-stream
// (OnClientGone).
//
// Who may call it: the server (the HTTP API, /metrics). Thread-safe:
// HttpExchange's methods may be called from any thread; Stop from any thread,
// once or more.
#ifndef MUGL_SERVER_HTTP_HTTP_SERVER_H_
#define MUGL_SERVER_HTTP_HTTP_SERVER_H_

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "server/http/http_message.h"
#include "server/ops/metrics.h"

namespace mugl::server {

struct HttpServerOptions {
  // "host:port": an IPv4 or IPv6 address (bare or in brackets, "[::1]:8080");
  // an empty host is every IPv4 address; port 0 picks a free one.
  std::string address;
  // PEM files; both set: HTTPS only.
  std::string tls_cert_path;
  std::string tls_key_path;
  // Threads running the connections' I/O (and the handlers).
  int io_threads = 2;
  absl::Duration request_timeout = absl::Seconds(10);
  absl::Duration idle_timeout = absl::Seconds(5);
  absl::Duration write_timeout = absl::Seconds(30);
  int max_connections = 10000;
  int keep_alive_max_requests = 1000;
  size_t max_body_bytes = 64 * 1024;
  size_t max_header_bytes = 64 * 1024;
  int max_header_count = 64;
  // Used in log lines, metrics and error messages ("http", "metrics").
  std::string name = "http";
  ServerMetrics* metrics = nullptr;  // may be null
};

// One request and its answer. Exactly one of Respond or StartStream (then
// WriteChunk until one with `last`), or Abort, ends it; after that the
// connection reads its next request or closes.
class HttpExchange {
 public:
  virtual ~HttpExchange() = default;
  virtual const HttpRequest& request() const = 0;
  // The whole response (Content-Length set from the body).
  virtual void Respond(HttpResponse response) = 0;
  // A chunked response: `head`'s status and headers go out with the first
  // chunk (its body is ignored).
  virtual void StartStream(HttpResponse head) = 0;
  // Writes `data` as a chunk (and, with `last`, the end of the body), then
  // calls `done(ok)` on an I/O thread; !ok: the connection is gone. One
  // chunk in flight at a time.
  virtual void WriteChunk(std::string data, bool last,
                          std::function<void(bool ok)> done) = 0;
  // WriteChunk without a copy: `data` must stay valid and unchanged until
  // `done` runs.
  virtual void WriteBorrowedChunk(const std::string& data, bool last,
                                  std::function<void(bool ok)> done) = 0;
  // Closes the connection now (a stalled reader): writes in flight complete
  // with !ok, and the exchange is over.
  virtual void Abort() = 0;
  // `gone` runs once (on an I/O thread) if the client closes its connection
  // while the response is streaming; not after the exchange is over.
  virtual void OnClientGone(std::function<void()> gone) = 0;
  // `expired` runs once (on an I/O thread) at `deadline` unless the exchange
  // is over by then.
  virtual void OnDeadline(absl::Time deadline,
                          std::function<void()> expired) = 0;
};

using HttpHandler = std::function<void(std::shared_ptr<HttpExchange>)>;

struct HttpRoute {
  std::string method;  // "GET", "POST"
  std::string path;    // exact, e.g. "/v1/motions:generate"
  HttpHandler handler;
};

class HttpServer {
 public:
  // Binds, listens and starts the I/O threads. InvalidArgument for malformed
  // options, Unavailable if the address cannot be bound or the TLS files
  // cannot be loaded. A path no route has: 404; a route's path with another
  // method: 405; HEAD on a GET route: the GET's response head alone.
  static absl::StatusOr<std::unique_ptr<HttpServer>> Start(
      const HttpServerOptions& options, std::vector<HttpRoute> routes);
  ~HttpServer();  // Stop
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const;
  bool tls() const;
  // Connections open now (refused ones not counted).
  int connections() const;

  // Stops accepting, closes idle connections, lets responses in progress
  // finish for up to `grace`, then closes every connection and joins the
  // threads.
  void Stop(absl::Duration grace = absl::Seconds(2));

  class Impl;

 private:
  explicit HttpServer(std::shared_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_SERVER_H_
