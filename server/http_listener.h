// An HTTP/1.1 listener on cpp-httplib (Debian's libcpp-httplib-dev): binds
// host:port (TLS when a certificate is given), serves each connection on a
// fixed pool of threads with the given socket timeouts and size limits, and
// answers every error the library produces itself (unknown path, body too
// large, malformed request) with the JSON error object of http_status.h.
// What it serves is up to the caller, who installs the routes on the
// library's Server before it starts.
//
// Who may call it: the server (the HTTP API and /metrics). Thread-safe:
// routes run on the pool's threads; Stop may be called from any thread,
// once or more.
#ifndef MUGL_SERVER_HTTP_LISTENER_H_
#define MUGL_SERVER_HTTP_LISTENER_H_

#include <httplib.h>

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace mugl::server {

struct HttpListenerOptions {
  // "host:port": an IPv4 or IPv6 address (bare or in brackets, "[::1]:8080");
  // an empty host is every IPv4 address; port 0 picks a free one.
  std::string address;
  // PEM files; both set: HTTPS only.
  std::string tls_cert_path;
  std::string tls_key_path;
  // Connections served at once; more wait for a free thread.
  int threads = 64;
  // A request's line and headers must arrive within this, and so must each
  // piece of its body.
  absl::Duration read_timeout = absl::Seconds(10);
  // A response write that makes no progress for this long fails (the reader
  // stopped reading): the connection is closed.
  absl::Duration write_timeout = absl::Seconds(30);
  absl::Duration keep_alive_timeout = absl::Seconds(5);
  int keep_alive_max_requests = 1000;
  // Larger bodies are refused (413) before they are read.
  size_t max_body_bytes = 64 * 1024;
  // Requests with more header fields are refused (431). The library itself
  // refuses a request line or header line over 8 KiB (400).
  int max_header_count = 64;
  // Used in log lines and error messages ("http", "metrics").
  std::string name = "http";
};

class HttpListener {
 public:
  // Binds, installs the routes (`install_routes` is called once, before the
  // first connection) and starts serving. InvalidArgument for a malformed
  // address, Unavailable if it cannot be bound or the TLS files cannot be
  // loaded.
  static absl::StatusOr<std::unique_ptr<HttpListener>> Start(
      const HttpListenerOptions& options,
      const std::function<void(httplib::Server&)>& install_routes);
  ~HttpListener();  // Stop
  HttpListener(const HttpListener&) = delete;
  HttpListener& operator=(const HttpListener&) = delete;

  int port() const { return port_; }
  bool tls() const { return tls_; }

  // Stops accepting, lets the requests in progress finish (an idle
  // keep-alive connection is closed within keep_alive_timeout) and joins the
  // threads.
  void Stop();

 private:
  HttpListener(std::unique_ptr<httplib::Server> server, int port, bool tls);

  const std::unique_ptr<httplib::Server> server_;
  const int port_;
  const bool tls_;
  absl::Mutex stop_mu_;
  std::thread thread_ ABSL_GUARDED_BY(stop_mu_);
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_LISTENER_H_
