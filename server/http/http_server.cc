#include "server/http/http_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <array>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <list>
#include <optional>
#include <thread>
#include <type_traits>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "motion/http_status_codes.h"
#include "server/http/http_status.h"
#include "server/ops/log.h"

namespace mugl::server {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = net::ip::tcp;

namespace {

// How long a closing connection keeps reading (and discarding) what its
// client still sends after the answer, so that the client reads the answer
// instead of a reset; and how much it reads at most.
constexpr auto kLinger = std::chrono::seconds(2);
constexpr size_t kMaxLingerBytes = 64 << 20;
// Connections being refused (503) at once; beyond, new ones are closed.
constexpr int kMaxRefusing = 1024;

std::string Str(beast::string_view text) {
  return std::string(text.data(), text.size());
}

std::chrono::steady_clock::duration ToSteady(absl::Duration d) {
  return std::chrono::microseconds(absl::ToInt64Microseconds(d));
}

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

HttpResponse ErrorResponse(int status, const std::string& message) {
  HttpResponse response;
  response.status = status;
  response.content_type = "application/json";
  response.body = ErrorObjectJson(CodeForHttpStatus(status), message);
  return response;
}

// The head of a chunked response.
std::string ChunkedHead(const HttpResponse& head, bool keep_alive) {
  std::string out = absl::StrCat(
      "HTTP/1.1 ", head.status, " ",
      Str(http::obsolete_reason(static_cast<http::status>(head.status))),
      "\r\n");
  if (!head.content_type.empty()) {
    absl::StrAppend(&out, "Content-Type: ", head.content_type, "\r\n");
  }
  for (const auto& [name, value] : head.headers) {
    absl::StrAppend(&out, name, ": ", value, "\r\n");
  }
  absl::StrAppend(&out, "Transfer-Encoding: chunked\r\n",
                  keep_alive ? "" : "Connection: close\r\n", "\r\n");
  return out;
}

}  // namespace

// What sessions share: options, routes, the I/O context and the count of
// connections. Sessions hold it (shared) so it outlives every one of them.
class HttpServer::Impl : public std::enable_shared_from_this<Impl> {
 public:
  class SessionBase;

  Impl(HttpServerOptions options, std::vector<HttpRoute> routes)
      : options_(std::move(options)),
        routes_(std::move(routes)),
        acceptor_(net::make_strand(ioc_)) {}

  absl::Status Listen(const HostPort& bind_to);
  void StartThreads();
  void Stop(absl::Duration grace);

  const HttpServerOptions& options() const { return options_; }
  net::ssl::context* ssl() { return ssl_ ? &*ssl_ : nullptr; }
  // The route for `method` `path`, 404 or 405 otherwise.
  const HttpRoute* FindRoute(const std::string& method, const std::string& path,
                             int* error) const;

  // Runs `fn` on `executor` while the I/O threads run; after Stop joined
  // them, at once on the calling thread.
  // (Inline when the caller already runs on `executor`, e.g. a write's
  // completion starting the next write.)
  template <typename Executor, typename Fn>
  void Dispatch(const Executor& executor, Fn&& fn) {
    {
      absl::ReaderMutexLock lock(&mu_);
      if (!joined_) {
        net::dispatch(executor, std::forward<Fn>(fn));
        return;
      }
    }
    fn();
  }

  void Added(SessionBase* session, bool refusing);
  void Removed(SessionBase* session, bool refusing);
  int connections() const { return connections_.load(); }
  bool stopping() const { return stopping_.load(); }
  void CountClose(absl::string_view reason);
  int port() const { return port_; }

 private:
  void Accept();
  void OnAccept(beast::error_code ec, tcp::socket socket);

  const HttpServerOptions options_;
  const std::vector<HttpRoute> routes_;
  net::io_context ioc_;
  std::optional<net::ssl::context> ssl_;
  tcp::acceptor acceptor_;
  std::optional<net::steady_timer> accept_retry_;
  std::vector<std::thread> threads_;
  std::optional<net::executor_work_guard<net::io_context::executor_type>> work_;
  int port_ = 0;
  std::atomic<int> connections_{0};
  std::atomic<int> refusing_{0};
  std::atomic<bool> stopping_{false};

  absl::Mutex mu_;
  bool joined_ ABSL_GUARDED_BY(mu_) = false;
  std::list<std::weak_ptr<SessionBase>> sessions_ ABSL_GUARDED_BY(mu_);
  absl::flat_hash_map<SessionBase*,
                      std::list<std::weak_ptr<SessionBase>>::iterator>
      session_index_ ABSL_GUARDED_BY(mu_);

 public:
  // Registered sessions, for Stop.
  void Register(const std::shared_ptr<SessionBase>& session);
  std::vector<std::shared_ptr<SessionBase>> LiveSessions();
};

class HttpServer::Impl::SessionBase
    : public std::enable_shared_from_this<SessionBase> {
 public:
  virtual ~SessionBase() = default;
  virtual void Run() = 0;
  // Posted to the session's strand: close if waiting for a request / close.
  virtual void StopIfIdle() = 0;
  virtual void StopNow() = 0;
};

namespace {

using SessionBase = HttpServer::Impl::SessionBase;

// One connection, on its own strand. Stream is beast::tcp_stream or
// beast::ssl_stream<beast::tcp_stream>.
template <typename Stream>
class Session final : public SessionBase {
 public:
  Session(std::shared_ptr<HttpServer::Impl> server, tcp::socket socket,
          bool refusing);
  Session(std::shared_ptr<HttpServer::Impl> server, tcp::socket socket,
          net::ssl::context& ssl, bool refusing);
  ~Session() override { server_->Removed(this, refusing_); }

  void Run() override;
  void StopIfIdle() override {
    auto me = self();
    OnStrand([me] {
      if (me->idle_) me->Close();
    });
  }
  void StopNow() override {
    auto me = self();
    OnStrand([me] { me->Close(); });
  }
  void Close();

  // The exchange's requests, posted to the strand.
  void Respond(uint64_t exchange, HttpResponse response);
  void StartStream(uint64_t exchange, HttpResponse head);
  // `borrowed` when not null (the caller keeps it until `done`), else
  // `owned`.
  void WriteChunk(uint64_t exchange, std::string owned,
                  const std::string* borrowed, bool last,
                  std::function<void(bool)> done);
  void Abort(uint64_t exchange);
  void OnClientGone(uint64_t exchange, std::function<void()> gone);
  void OnDeadline(uint64_t exchange, absl::Time deadline,
                  std::function<void()> expired);

  template <typename Fn>
  void OnStrand(Fn&& fn) {
    server_->Dispatch(executor_, std::forward<Fn>(fn));
  }

 private:
  bool tls() const { return !std::is_same_v<Stream, beast::tcp_stream>; }
  tcp::socket& socket() { return beast::get_lowest_layer(stream_).socket(); }
  std::shared_ptr<Session> self() {
    return std::static_pointer_cast<Session>(shared_from_this());
  }

  void Begin();
  void ReadRequest();
  void ReadHeader();
  void OnHeader(beast::error_code ec);
  void OnBody(beast::error_code ec);
  void ReadFailed(beast::error_code ec);
  void Dispatch();
  // Ends the exchange and reads the next request or closes.
  void ExchangeOver(bool write_ok);
  // Answers `status` with the error object and closes.
  void RefuseRequest(int status, const std::string& message,
                     absl::string_view reason);
  void WriteResponse(HttpResponse response, bool keep_alive);
  void ArmReadDeadline(std::chrono::steady_clock::time_point deadline);
  void WatchForClientGone(uint64_t exchange);
  void GracefulClose();
  void Drain();

  const std::shared_ptr<HttpServer::Impl> server_;
  const net::any_io_executor executor_;
  Stream stream_;
  const bool refusing_;
  const std::chrono::steady_clock::time_point accepted_at_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  net::steady_timer deadline_;
  net::steady_timer call_deadline_;  // an exchange's own (OnDeadline)
  bool read_timed_out_ = false;
  bool idle_ = false;
  bool closed_ = false;
  bool first_request_ = true;
  int requests_ = 0;
  std::string peer_;

  // The exchange in progress (0: none).
  uint64_t exchange_ = 0;
  uint64_t next_exchange_ = 1;
  bool keep_alive_ = false;
  bool head_request_ = false;  // HEAD: the response's head alone
  bool streaming_ = false;
  bool head_sent_ = false;
  HttpResponse stream_head_;
  std::function<void()> gone_;
  bool watching_ = false;
  // Buffers of the write in flight.
  std::shared_ptr<http::response<http::string_body>> response_;
  std::string head_text_, chunk_data_;
  char chunk_prefix_[24];
  // Where a closing connection discards what its client still sends;
  // allocated only then (idle connections cost no such buffer).
  std::unique_ptr<std::array<char, 4096>> scratch_;
  size_t drained_ = 0;
};

// One request's answer, handed to its route: forwards to its session, which
// checks on its strand that the exchange is still the current one.
template <typename Stream>
class Exchange final : public HttpExchange {
 public:
  Exchange(std::shared_ptr<Session<Stream>> session, uint64_t id,
           HttpRequest request)
      : session_(std::move(session)), id_(id), request_(std::move(request)) {}

  const HttpRequest& request() const override { return request_; }
  void Respond(HttpResponse response) override {
    session_->Respond(id_, std::move(response));
  }
  void StartStream(HttpResponse head) override {
    session_->StartStream(id_, std::move(head));
  }
  void WriteChunk(std::string data, bool last,
                  std::function<void(bool ok)> done) override {
    session_->WriteChunk(id_, std::move(data), nullptr, last, std::move(done));
  }
  void WriteBorrowedChunk(const std::string& data, bool last,
                          std::function<void(bool ok)> done) override {
    session_->WriteChunk(id_, std::string(), &data, last, std::move(done));
  }
  void Abort() override { session_->Abort(id_); }
  void OnClientGone(std::function<void()> gone) override {
    session_->OnClientGone(id_, std::move(gone));
  }
  void OnDeadline(absl::Time deadline, std::function<void()> expired) override {
    session_->OnDeadline(id_, deadline, std::move(expired));
  }

 private:
  const std::shared_ptr<Session<Stream>> session_;  // kept alive by it
  const uint64_t id_;
  const HttpRequest request_;
};

template <typename Stream>
Session<Stream>::Session(std::shared_ptr<HttpServer::Impl> server,
                         tcp::socket socket, bool refusing)
    : server_(std::move(server)),
      executor_(socket.get_executor()),
      stream_(std::move(socket)),
      refusing_(refusing),
      accepted_at_(std::chrono::steady_clock::now()),
      deadline_(executor_),
      call_deadline_(executor_) {}

template <typename Stream>
Session<Stream>::Session(std::shared_ptr<HttpServer::Impl> server,
                         tcp::socket socket, net::ssl::context& ssl,
                         bool refusing)
    : server_(std::move(server)),
      executor_(socket.get_executor()),
      stream_(std::move(socket), ssl),
      refusing_(refusing),
      accepted_at_(std::chrono::steady_clock::now()),
      deadline_(executor_),
      call_deadline_(executor_) {}

template <typename Stream>
void Session<Stream>::Run() {
  beast::error_code ec;
  const tcp::endpoint remote = socket().remote_endpoint(ec);
  if (!ec)
    peer_ = absl::StrCat(remote.address().to_string(), ":", remote.port());
  socket().set_option(tcp::no_delay(true), ec);
  auto me = self();
  OnStrand([me] {
    if constexpr (std::is_same_v<Stream, beast::tcp_stream>) {
      me->Begin();
    } else {
      me->ArmReadDeadline(me->accepted_at_ +
                          ToSteady(me->server_->options().request_timeout));
      me->stream_.async_handshake(net::ssl::stream_base::server,
                                  [me](beast::error_code ec) {
                                    me->deadline_.cancel();
                                    if (ec || me->closed_) {
                                      me->server_->CountClose("tls_handshake");
                                      me->Close();
                                      return;
                                    }
                                    me->Begin();
                                  });
    }
  });
}

template <typename Stream>
void Session<Stream>::Begin() {
  if (refusing_) {
    keep_alive_ = false;
    WriteResponse(
        ErrorResponse(503, absl::StrCat("the server has its most connections "
                                        "open (",
                                        server_->options().max_connections,
                                        "); retry later")),
        false);
    return;
  }
  ReadRequest();
}

template <typename Stream>
void Session<Stream>::ArmReadDeadline(
    std::chrono::steady_clock::time_point deadline) {
  read_timed_out_ = false;
  deadline_.expires_at(deadline);
  auto me = self();
  deadline_.async_wait([me](beast::error_code ec) {
    if (ec || me->closed_) return;  // cancelled: the read finished
    me->read_timed_out_ = true;
    beast::error_code ignored;
    me->socket().cancel(ignored);  // the read completes, aborted
  });
}

template <typename Stream>
void Session<Stream>::ReadRequest() {
  if (closed_) return;
  if (server_->stopping()) {
    GracefulClose();
    return;
  }
  parser_.emplace();
  parser_->body_limit(server_->options().max_body_bytes);
  parser_->header_limit(
      static_cast<std::uint32_t>(server_->options().max_header_bytes));
  if (first_request_ || buffer_.size() > 0) {
    ArmReadDeadline(
        (first_request_ ? accepted_at_ : std::chrono::steady_clock::now()) +
        ToSteady(server_->options().request_timeout));
    ReadHeader();
    return;
  }
  // Idle between keep-alive requests: wait for the next one's first bytes.
  idle_ = true;
  ArmReadDeadline(std::chrono::steady_clock::now() +
                  ToSteady(server_->options().idle_timeout));
  auto me = self();
  stream_.async_read_some(
      buffer_.prepare(4096), [me](beast::error_code ec, size_t n) {
        me->idle_ = false;
        me->deadline_.cancel();
        if (ec || me->closed_) {
          if (me->read_timed_out_) me->server_->CountClose("idle_timeout");
          me->Close();
          return;
        }
        me->buffer_.commit(n);
        me->ArmReadDeadline(std::chrono::steady_clock::now() +
                            ToSteady(me->server_->options().request_timeout));
        me->ReadHeader();
      });
}

template <typename Stream>
void Session<Stream>::ReadHeader() {
  auto me = self();
  http::async_read_header(
      stream_, buffer_, *parser_,
      [me](beast::error_code ec, size_t) { me->OnHeader(ec); });
}

template <typename Stream>
void Session<Stream>::OnHeader(beast::error_code ec) {
  if (ec) {
    ReadFailed(ec);
    return;
  }
  const auto& head = parser_->get();
  const int count =
      static_cast<int>(std::distance(head.base().begin(), head.base().end()));
  if (count > server_->options().max_header_count) {
    deadline_.cancel();
    RefuseRequest(431,
                  absl::StrCat("headers: ", count, " header fields; at most ",
                               server_->options().max_header_count),
                  "too_many_headers");
    return;
  }
  if (parser_->is_done()) {
    OnBody({});
    return;
  }
  auto me = self();
  auto read_body = [me] {
    http::async_read(me->stream_, me->buffer_, *me->parser_,
                     [me](beast::error_code ec, size_t) { me->OnBody(ec); });
  };
  if (absl::EqualsIgnoreCase(Str(head[http::field::expect]), "100-continue")) {
    head_text_ = "HTTP/1.1 100 Continue\r\n\r\n";
    net::async_write(stream_, net::buffer(head_text_),
                     [me, read_body](beast::error_code ec, size_t) {
                       if (ec || me->closed_) {
                         me->Close();
                         return;
                       }
                       read_body();
                     });
    return;
  }
  read_body();
}

template <typename Stream>
void Session<Stream>::OnBody(beast::error_code ec) {
  deadline_.cancel();
  if (ec) {
    ReadFailed(ec);
    return;
  }
  first_request_ = false;
  Dispatch();
}

template <typename Stream>
void Session<Stream>::ReadFailed(beast::error_code ec) {
  deadline_.cancel();
  if (closed_) return;
  const bool got_some = parser_.has_value() && parser_->got_some();
  if (read_timed_out_) {
    if (!got_some && buffer_.size() == 0) {
      server_->CountClose("idle_timeout");
      Close();  // nothing of a request came: close quietly
    } else if (tls()) {
      server_->CountClose("request_timeout");
      Close();  // a cancelled TLS read leaves the stream unusable
    } else {
      RefuseRequest(408,
                    absl::StrCat("the request did not arrive within ",
                                 absl::FormatDuration(
                                     server_->options().request_timeout)),
                    "request_timeout");
    }
    return;
  }
  if (ec == http::error::end_of_stream || ec == net::error::eof ||
      ec == net::error::connection_reset) {
    Close();
    return;
  }
  if (ec == http::error::body_limit) {
    RefuseRequest(413,
                  absl::StrCat("body: larger than ",
                               server_->options().max_body_bytes, " bytes"),
                  "body_too_large");
    return;
  }
  if (ec == http::error::header_limit) {
    RefuseRequest(431,
                  absl::StrCat("headers: larger than ",
                               server_->options().max_header_bytes, " bytes"),
                  "headers_too_large");
    return;
  }
  if (ec.category() ==
      http::make_error_code(http::error::bad_target).category()) {
    RefuseRequest(400, absl::StrCat("malformed request: ", ec.message()),
                  "bad_request");
    return;
  }
  Close();
}

template <typename Stream>
void Session<Stream>::Dispatch() {
  http::request<http::string_body> message = parser_->release();
  parser_.reset();
  HttpRequest request;
  request.method = Str(message.method_string());
  request.target = Str(message.target());
  const size_t question = request.target.find('?');
  request.path = request.target.substr(0, question);
  if (question != std::string::npos) {
    request.query =
        ParseQuery(absl::string_view(request.target).substr(question + 1));
  }
  for (const auto& field : message.base()) {
    request.headers.emplace_back(Str(field.name_string()), Str(field.value()));
  }
  request.body = std::move(message.body());
  request.peer = peer_;
  ++requests_;
  keep_alive_ = message.keep_alive() && !server_->stopping() &&
                requests_ < server_->options().keep_alive_max_requests;
  exchange_ = next_exchange_++;
  streaming_ = false;
  head_sent_ = false;
  gone_ = nullptr;

  // HEAD is GET without the body (its headers, Content-Length included).
  head_request_ = request.method == "HEAD";
  int error = 0;
  const HttpRoute* route =
      server_->FindRoute(head_request_ ? std::string("GET") : request.method,
                         request.path, &error);
  if (route == nullptr) {
    HttpResponse response = ErrorResponse(
        error, error == 404 ? absl::StrCat("no such endpoint: ", request.method,
                                           " ", request.path)
                            : absl::StrCat("method ", request.method,
                                           " not allowed here"));
    WriteResponse(std::move(response), keep_alive_);
    return;
  }
  route->handler(std::make_shared<Exchange<Stream>>(self(), exchange_,
                                                    std::move(request)));
}

template <typename Stream>
void Session<Stream>::RefuseRequest(int status, const std::string& message,
                                    absl::string_view reason) {
  server_->CountClose(reason);
  exchange_ = next_exchange_++;
  keep_alive_ = false;
  WriteResponse(ErrorResponse(status, message), false);
}

template <typename Stream>
void Session<Stream>::WriteResponse(HttpResponse response, bool keep_alive) {
  if (closed_) return;
  response_ = std::make_shared<http::response<http::string_body>>(
      static_cast<http::status>(response.status), 11);
  if (!response.content_type.empty()) {
    response_->set(http::field::content_type, response.content_type);
  }
  for (auto& [name, value] : response.headers) response_->insert(name, value);
  response_->body() = std::move(response.body);
  response_->keep_alive(keep_alive);
  response_->prepare_payload();
  beast::get_lowest_layer(stream_).expires_after(
      ToSteady(server_->options().write_timeout));
  auto me = self();
  if (head_request_) {
    auto head = std::make_shared<http::response<http::empty_body>>(
        response_->result(), 11);
    for (const auto& field : response_->base()) {
      head->insert(field.name_string(), field.value());
    }
    response_.reset();
    http::async_write(stream_, *head, [me, head](beast::error_code ec, size_t) {
      beast::get_lowest_layer(me->stream_).expires_never();
      me->ExchangeOver(!ec);
    });
    return;
  }
  http::async_write(stream_, *response_, [me](beast::error_code ec, size_t) {
    beast::get_lowest_layer(me->stream_).expires_never();
    me->response_.reset();
    me->ExchangeOver(!ec);
  });
}

template <typename Stream>
void Session<Stream>::ExchangeOver(bool write_ok) {
  exchange_ = 0;
  call_deadline_.cancel();
  streaming_ = false;
  gone_ = nullptr;
  if (closed_) return;
  if (!write_ok) {
    Close();
  } else if (keep_alive_) {
    ReadRequest();
  } else {
    GracefulClose();
  }
}

template <typename Stream>
void Session<Stream>::Respond(uint64_t exchange, HttpResponse response) {
  auto me = self();
  OnStrand([me, exchange, response = std::move(response)]() mutable {
    if (me->exchange_ != exchange || me->closed_ || me->streaming_) return;
    me->WriteResponse(std::move(response), me->keep_alive_);
  });
}

template <typename Stream>
void Session<Stream>::StartStream(uint64_t exchange, HttpResponse head) {
  auto me = self();
  OnStrand([me, exchange, head = std::move(head)]() mutable {
    if (me->exchange_ != exchange || me->closed_) return;
    me->streaming_ = true;
    me->stream_head_ = std::move(head);
  });
}

template <typename Stream>
void Session<Stream>::WriteChunk(uint64_t exchange, std::string owned,
                                 const std::string* borrowed, bool last,
                                 std::function<void(bool)> done) {
  auto me = self();
  OnStrand([me, exchange, owned = std::move(owned), borrowed, last,
            done = std::move(done)]() mutable {
    if (me->exchange_ != exchange || me->closed_ || !me->streaming_) {
      done(false);
      return;
    }
    std::vector<net::const_buffer> buffers;
    if (!me->head_sent_) {
      me->head_text_ = ChunkedHead(me->stream_head_, me->keep_alive_);
      me->head_sent_ = true;
      buffers.push_back(net::buffer(me->head_text_));
      // From the head on, a client that closes is noticed at once.
      me->WatchForClientGone(exchange);
    }
    const std::string* payload = borrowed;
    if (payload == nullptr) {
      me->chunk_data_ = std::move(owned);
      payload = &me->chunk_data_;
    }
    static constexpr char kCrLf[] = "\r\n";
    if (!payload->empty()) {
      const int n = std::snprintf(me->chunk_prefix_, sizeof(me->chunk_prefix_),
                                  "%zx\r\n", payload->size());
      buffers.push_back(net::buffer(me->chunk_prefix_, static_cast<size_t>(n)));
      buffers.push_back(net::buffer(*payload));
      buffers.push_back(net::buffer(kCrLf, 2));
    }
    static constexpr char kLastChunk[] = "0\r\n\r\n";
    if (last) buffers.push_back(net::buffer(kLastChunk, 5));
    beast::get_lowest_layer(me->stream_)
        .expires_after(ToSteady(me->server_->options().write_timeout));
    net::async_write(
        me->stream_, buffers,
        [me, last, done = std::move(done)](beast::error_code ec, size_t) {
          beast::get_lowest_layer(me->stream_).expires_never();
          const bool ok = !ec && !me->closed_;
          if (last || !ok) me->ExchangeOver(ok);
          done(ok);
        });
  });
}

template <typename Stream>
void Session<Stream>::Abort(uint64_t exchange) {
  auto me = self();
  OnStrand([me, exchange] {
    if (me->exchange_ != exchange) return;
    me->Close();
  });
}

template <typename Stream>
void Session<Stream>::OnClientGone(uint64_t exchange,
                                   std::function<void()> gone) {
  auto me = self();
  OnStrand([me, exchange, gone = std::move(gone)]() mutable {
    if (me->exchange_ != exchange || me->closed_) return;
    me->gone_ = std::move(gone);
  });
}

template <typename Stream>
void Session<Stream>::OnDeadline(uint64_t exchange, absl::Time deadline,
                                 std::function<void()> expired) {
  auto me = self();
  OnStrand([me, exchange, deadline, expired = std::move(expired)]() mutable {
    if (me->exchange_ != exchange || me->closed_) return;
    me->call_deadline_.expires_after(
        ToSteady(std::max(absl::ZeroDuration(), deadline - absl::Now())));
    me->call_deadline_.async_wait(
        [me, exchange, expired = std::move(expired)](beast::error_code ec) {
          if (ec || me->exchange_ != exchange) return;
          expired();
        });
  });
}

template <typename Stream>
void Session<Stream>::WatchForClientGone(uint64_t exchange) {
  if (watching_ || closed_) return;
  watching_ = true;
  auto me = self();
  socket().async_wait(
      tcp::socket::wait_read, [me, exchange](beast::error_code ec) {
        me->watching_ = false;
        if (me->closed_) return;
        if (me->exchange_ != exchange) {
          // Fired for an earlier exchange (its client sent the next
          // request): watch the stream now running, if one is.
          if (me->exchange_ != 0 && me->streaming_ && me->head_sent_) {
            me->WatchForClientGone(me->exchange_);
          }
          return;
        }
        bool gone = static_cast<bool>(ec);
        if (!gone) {
          char byte;
          const ssize_t n = ::recv(me->socket().native_handle(), &byte, 1,
                                   MSG_PEEK | MSG_DONTWAIT);
          gone = n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
        }
        if (!gone) return;  // the client sent more (its next request): fine
        std::function<void()> notify = std::move(me->gone_);
        me->gone_ = nullptr;
        me->Close();
        if (notify) notify();
      });
}

template <typename Stream>
void Session<Stream>::GracefulClose() {
  if (closed_) return;
  idle_ = false;
  auto me = self();
  if constexpr (std::is_same_v<Stream, beast::tcp_stream>) {
    beast::error_code ignored;
    socket().shutdown(tcp::socket::shutdown_send, ignored);
    deadline_.expires_after(kLinger);
    deadline_.async_wait([me](beast::error_code ec) {
      if (!ec) me->Close();
    });
    Drain();
  } else {
    beast::get_lowest_layer(stream_).expires_after(kLinger);
    stream_.async_shutdown([me](beast::error_code) { me->Close(); });
  }
}

template <typename Stream>
void Session<Stream>::Drain() {
  if (scratch_ == nullptr)
    scratch_ = std::make_unique<std::array<char, 4096>>();
  auto me = self();
  socket().async_read_some(
      net::buffer(*scratch_), [me](beast::error_code ec, size_t n) {
        me->drained_ += n;
        if (ec || me->closed_ || me->drained_ > kMaxLingerBytes) {
          me->Close();
          return;
        }
        me->Drain();
      });
}

template <typename Stream>
void Session<Stream>::Close() {
  if (closed_) return;
  closed_ = true;
  idle_ = false;
  deadline_.cancel();
  call_deadline_.cancel();
  beast::error_code ignored;
  socket().shutdown(tcp::socket::shutdown_both, ignored);
  socket().close(ignored);
  if (gone_ && streaming_) {
    // The connection is gone while a stream waits: tell its call.
    std::function<void()> notify = std::move(gone_);
    gone_ = nullptr;
    notify();
  }
}

}  // namespace

// --- HttpServer::Impl -------------------------------------------------------

const HttpRoute* HttpServer::Impl::FindRoute(const std::string& method,
                                             const std::string& path,
                                             int* error) const {
  *error = 404;
  for (const HttpRoute& route : routes_) {
    if (route.path != path) continue;
    if (route.method == method) return &route;
    *error = 405;
  }
  return nullptr;
}

absl::Status HttpServer::Impl::Listen(const HostPort& bind_to) {
  if (!options_.tls_cert_path.empty()) {
    ssl_.emplace(net::ssl::context::tls_server);
    beast::error_code ec;
    ssl_->set_options(
        net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
            net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 |
            net::ssl::context::no_tlsv1_1,
        ec);
    if (!ec) ssl_->use_certificate_chain_file(options_.tls_cert_path, ec);
    if (!ec) {
      ssl_->use_private_key_file(options_.tls_key_path, net::ssl::context::pem,
                                 ec);
    }
    if (ec) {
      return absl::UnavailableError(
          absl::StrCat(options_.name, ": cannot load the TLS certificate \"",
                       options_.tls_cert_path, "\" and key \"",
                       options_.tls_key_path, "\": ", ec.message()));
    }
  }
  beast::error_code ec;
  const net::ip::address address = net::ip::make_address(bind_to.host, ec);
  const tcp::endpoint endpoint(address,
                               static_cast<unsigned short>(bind_to.port));
  if (!ec) acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat(options_.name, ": cannot listen on \"", options_.address,
                     "\": ", ec.message()));
  }
  port_ = acceptor_.local_endpoint().port();
  return absl::OkStatus();
}

void HttpServer::Impl::StartThreads() {
  work_.emplace(net::make_work_guard(ioc_));
  auto me = shared_from_this();
  net::post(acceptor_.get_executor(), [me] { me->Accept(); });
  for (int i = 0; i < options_.io_threads; ++i) {
    threads_.emplace_back([this] { ioc_.run(); });
  }
}

void HttpServer::Impl::Accept() {
  if (stopping_) return;
  auto me = shared_from_this();
  acceptor_.async_accept(net::make_strand(ioc_),
                         [me](beast::error_code ec, tcp::socket socket) {
                           me->OnAccept(ec, std::move(socket));
                         });
}

void HttpServer::Impl::OnAccept(beast::error_code ec, tcp::socket socket) {
  if (stopping_ || !acceptor_.is_open()) return;
  if (ec) {
    // Out of file descriptors (or another transient failure): wait a
    // moment instead of spinning, then accept again.
    LogEvent(LogLevel::kWarning, "http_accept_failed",
             {{"listener", options_.name}, {"error", ec.message()}});
    accept_retry_.emplace(acceptor_.get_executor());
    accept_retry_->expires_after(std::chrono::milliseconds(50));
    auto me = shared_from_this();
    accept_retry_->async_wait([me](beast::error_code) { me->Accept(); });
    return;
  }
  const bool refusing = connections_.load() >= options_.max_connections;
  if (refusing && refusing_.load() >= kMaxRefusing) {
    beast::error_code ignored;
    socket.close(ignored);  // too many already being refused: no 503
    if (options_.metrics != nullptr) {
      options_.metrics->AddHttpConnectionRefused(options_.name);
    }
  } else {
    std::shared_ptr<SessionBase> session;
    if (ssl_) {
      session = std::make_shared<Session<beast::ssl_stream<beast::tcp_stream>>>(
          shared_from_this(), std::move(socket), *ssl_, refusing);
    } else {
      session = std::make_shared<Session<beast::tcp_stream>>(
          shared_from_this(), std::move(socket), refusing);
    }
    Added(session.get(), refusing);
    Register(session);
    session->Run();
  }
  Accept();
}

void HttpServer::Impl::Added(SessionBase*, bool refusing) {
  if (refusing) {
    ++refusing_;
    if (options_.metrics != nullptr) {
      options_.metrics->AddHttpConnectionRefused(options_.name);
    }
    return;
  }
  const int now = ++connections_;
  if (options_.metrics != nullptr) {
    options_.metrics->SetHttpConnections(options_.name, now);
  }
}

void HttpServer::Impl::Removed(SessionBase* session, bool refusing) {
  {
    absl::MutexLock lock(&mu_);
    auto it = session_index_.find(session);
    if (it != session_index_.end()) {
      sessions_.erase(it->second);
      session_index_.erase(it);
    }
  }
  if (refusing) {
    --refusing_;
    return;
  }
  const int now = --connections_;
  if (options_.metrics != nullptr) {
    options_.metrics->SetHttpConnections(options_.name, now);
  }
}

void HttpServer::Impl::CountClose(absl::string_view reason) {
  if (options_.metrics != nullptr) {
    options_.metrics->AddHttpConnectionClosed(options_.name, reason);
  }
}

void HttpServer::Impl::Register(const std::shared_ptr<SessionBase>& session) {
  absl::MutexLock lock(&mu_);
  sessions_.push_front(session);
  session_index_[session.get()] = sessions_.begin();
}

std::vector<std::shared_ptr<SessionBase>> HttpServer::Impl::LiveSessions() {
  std::vector<std::shared_ptr<SessionBase>> live;
  absl::MutexLock lock(&mu_);
  for (const std::weak_ptr<SessionBase>& weak : sessions_) {
    if (std::shared_ptr<SessionBase> session = weak.lock()) {
      live.push_back(std::move(session));
    }
  }
  return live;
}

void HttpServer::Impl::Stop(absl::Duration grace) {
  {
    absl::MutexLock lock(&mu_);
    if (joined_ || threads_.empty()) return;
  }
  stopping_ = true;
  auto me = shared_from_this();
  net::post(acceptor_.get_executor(), [me] {
    beast::error_code ignored;
    me->acceptor_.close(ignored);
    if (me->accept_retry_) me->accept_retry_->cancel();
  });
  // Idle connections close now; those answering get `grace` to finish.
  for (const std::shared_ptr<SessionBase>& session : LiveSessions()) {
    session->StopIfIdle();
  }
  const absl::Time until = absl::Now() + grace;
  while (connections_.load() + refusing_.load() > 0 && absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  for (const std::shared_ptr<SessionBase>& session : LiveSessions()) {
    session->StopNow();
  }
  work_.reset();
  // Closed sockets end every operation; the threads return once the last
  // handler ran.
  for (std::thread& thread : threads_) thread.join();
  {
    absl::MutexLock lock(&mu_);
    joined_ = true;
  }
  // Handlers queued after the threads returned run here, once.
  ioc_.restart();
  ioc_.poll();
}

// --- HttpServer -------------------------------------------------------------

absl::StatusOr<std::unique_ptr<HttpServer>> HttpServer::Start(
    const HttpServerOptions& options, std::vector<HttpRoute> routes) {
  absl::StatusOr<HostPort> bind_to =
      ParseHostPort(options.name, options.address);
  if (!bind_to.ok()) return bind_to.status();
  if (options.io_threads < 1 || options.keep_alive_max_requests < 1 ||
      options.max_header_count < 1 || options.max_connections < 1 ||
      options.request_timeout <= absl::ZeroDuration() ||
      options.idle_timeout <= absl::ZeroDuration() ||
      options.write_timeout <= absl::ZeroDuration()) {
    return absl::InvalidArgumentError(absl::StrCat(
        options.name,
        ": threads, connections, keep-alive requests and header count must "
        "be >= 1, timeouts > 0"));
  }
  auto impl = std::make_shared<Impl>(options, std::move(routes));
  if (absl::Status listening = impl->Listen(*bind_to); !listening.ok()) {
    return listening;
  }
  impl->StartThreads();
  return std::unique_ptr<HttpServer>(new HttpServer(std::move(impl)));
}

HttpServer::HttpServer(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

HttpServer::~HttpServer() { Stop(); }

int HttpServer::port() const { return impl_->port(); }
bool HttpServer::tls() const { return !impl_->options().tls_cert_path.empty(); }
int HttpServer::connections() const { return impl_->connections(); }

void HttpServer::Stop(absl::Duration grace) { impl_->Stop(grace); }

}  // namespace mugl::server
