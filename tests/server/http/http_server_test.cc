// The event-driven HTTP server (server/http/http_server.h) on its own, with
// toy routes, through raw loopback sockets: routing and JSON errors,
// keep-alive, every deadline (request, idle), the connection cap's 503, 413
// before the body, 400 and 431, chunked streaming from another thread, a
// client that leaves mid-stream, a connection that is never read from, and
// Stop with connections open.
#include "server/http/http_server.h"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"

namespace mugl::server {
namespace {

// A blocking loopback client socket.
class Client {
 public:
  explicit Client(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ =
        ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
  }
  ~Client() { Close(); }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  bool connected() const { return connected_; }
  bool Send(const std::string& bytes) {
    size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n =
          ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<size_t>(n);
    }
    return true;
  }
  // Reads until `until` is in what was read, EOF or the timeout; returns
  // everything read.
  std::string ReadUntil(absl::string_view until,
                        absl::Duration timeout = absl::Seconds(10)) {
    const absl::Time end = absl::Now() + timeout;
    while (!absl::StrContains(buffer_, until) && !eof_) {
      const absl::Duration left = end - absl::Now();
      if (left <= absl::ZeroDuration()) break;
      pollfd ready{fd_, POLLIN, 0};
      if (::poll(&ready, 1,
                 static_cast<int>(absl::ToInt64Milliseconds(left)) + 1) <= 0) {
        continue;
      }
      char chunk[65536];
      const ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
      if (n <= 0) {
        eof_ = true;
        break;
      }
      buffer_.append(chunk, static_cast<size_t>(n));
    }
    return buffer_;
  }
  // Reads until the server closes (or the timeout); true on EOF.
  bool AwaitEof(absl::Duration timeout = absl::Seconds(10)) {
    ReadUntil("\x01never\x02", timeout);
    return eof_;
  }
  void Forget() { buffer_.clear(); }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool eof_ = false;
  std::string buffer_;
};

std::string Get(const std::string& path, bool close = false) {
  return absl::StrCat("GET ", path, " HTTP/1.1\r\nHost: x\r\n",
                      close ? "Connection: close\r\n" : "", "\r\n");
}

class HttpServerTest : public ::testing::Test {
 protected:
  void Start(HttpServerOptions options = HttpServerOptions()) {
    options.address = "127.0.0.1:0";
    std::vector<HttpRoute> routes;
    routes.push_back({"GET", "/hello", [](std::shared_ptr<HttpExchange> ex) {
                        HttpResponse response;
                        response.content_type = "text/plain";
                        response.body =
                            absl::StrCat("hello ", ex->request().param("name"));
                        ex->Respond(std::move(response));
                      }});
    routes.push_back({"POST", "/echo", [](std::shared_ptr<HttpExchange> ex) {
                        HttpResponse response;
                        response.body = ex->request().body;
                        ex->Respond(std::move(response));
                      }});
    // Three chunks written from another thread, one at a time.
    routes.push_back({"GET", "/stream", [](std::shared_ptr<HttpExchange> ex) {
                        ex->StartStream(HttpResponse());
                        std::thread([ex] { WriteChunks(ex, 0); }).detach();
                      }});
    // A stream that waits, telling the test when its client leaves.
    routes.push_back({"GET", "/wait", [this](std::shared_ptr<HttpExchange> ex) {
                        ex->StartStream(HttpResponse());
                        ex->OnClientGone([this] { gone_.Notify(); });
                        ex->WriteChunk("first\n", false, [ex, this](bool) {
                          waiting_ = ex;  // holds it until the test ends
                        });
                      }});
    absl::StatusOr<std::unique_ptr<HttpServer>> server =
        HttpServer::Start(options, std::move(routes));
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
  }

  static void WriteChunks(std::shared_ptr<HttpExchange> ex, int i) {
    const bool last = i == 2;
    ex->WriteChunk(absl::StrCat("chunk ", i, "\n"), last,
                   [ex, i, last](bool ok) {
                     if (ok && !last) WriteChunks(ex, i + 1);
                   });
  }

  void TearDown() override {
    if (server_) server_->Stop(absl::Milliseconds(100));
  }

  std::unique_ptr<HttpServer> server_;
  absl::Notification gone_;
  std::shared_ptr<HttpExchange> waiting_;
};

TEST_F(HttpServerTest, RoutesAnswerAndUnknownOnesGetJsonErrorsOnOneConnection) {
  ASSERT_NO_FATAL_FAILURE(Start());
  Client client(server_->port());
  ASSERT_TRUE(client.connected());
  ASSERT_TRUE(client.Send(Get("/hello?name=a%20b")));
  EXPECT_TRUE(absl::StrContains(client.ReadUntil("hello a b"), "200 OK"));
  client.Forget();
  ASSERT_TRUE(client.Send(Get("/nothing")));
  std::string reply = client.ReadUntil("}");
  EXPECT_TRUE(absl::StrContains(reply, "404")) << reply;
  EXPECT_TRUE(absl::StrContains(reply, "\"code\":\"NOT_FOUND\"")) << reply;
  client.Forget();
  ASSERT_TRUE(client.Send("POST /hello HTTP/1.1\r\nContent-Length: 0\r\n\r\n"));
  reply = client.ReadUntil("}");
  EXPECT_TRUE(absl::StrContains(reply, "405")) << reply;
  client.Forget();
  // HEAD: GET's head, Content-Length included, and no body.
  ASSERT_TRUE(client.Send("HEAD /hello?name=x HTTP/1.1\r\nHost: x\r\n\r\n"));
  reply = client.ReadUntil("\r\n\r\n");
  EXPECT_TRUE(absl::StrContains(reply, "200 OK")) << reply;
  EXPECT_TRUE(absl::StrContains(reply, "Content-Length: 7")) << reply;
  client.Forget();
  ASSERT_TRUE(client.Send(Get("/hello?name=after")));
  reply = client.ReadUntil("hello after");
  EXPECT_EQ(reply.find("hello x"), std::string::npos) << reply;
  EXPECT_TRUE(absl::StrContains(reply, "hello after")) << reply;
  client.Forget();
  ASSERT_TRUE(client.Send(
      "POST /echo HTTP/1.1\r\nContent-Length: 5\r\nConnection: close\r\n\r\n"
      "abcde"));
  reply = client.ReadUntil("abcde");
  EXPECT_TRUE(absl::StrContains(reply, "200 OK")) << reply;
  EXPECT_TRUE(client.AwaitEof());
}

TEST_F(HttpServerTest, ATrickledRequestGets408AtItsDeadlineWhateverItSends) {
  HttpServerOptions options;
  options.request_timeout = absl::Milliseconds(400);
  ASSERT_NO_FATAL_FAILURE(Start(options));
  Client client(server_->port());
  ASSERT_TRUE(client.Send("GET /hello HTTP/1.1\r\n"));
  const absl::Time start = absl::Now();
  // A header line every 100 ms does not extend the deadline.
  for (int i = 0; i < 8; ++i) {
    if (!client.Send(absl::StrCat("X-Slow-", i, ": x\r\n"))) break;
    absl::SleepFor(absl::Milliseconds(100));
  }
  const std::string reply = client.ReadUntil("}", absl::Seconds(5));
  EXPECT_TRUE(absl::StrContains(reply, "408")) << reply;
  EXPECT_TRUE(absl::StrContains(reply, "DEADLINE_EXCEEDED")) << reply;
  EXPECT_TRUE(client.AwaitEof());
  EXPECT_LT(absl::Now() - start, absl::Seconds(3));
}

TEST_F(HttpServerTest, SilentAndIdleConnectionsAreClosedQuietly) {
  HttpServerOptions options;
  options.request_timeout = absl::Milliseconds(300);
  options.idle_timeout = absl::Milliseconds(300);
  ASSERT_NO_FATAL_FAILURE(Start(options));
  Client silent(server_->port());
  EXPECT_TRUE(silent.AwaitEof(absl::Seconds(5)));
  EXPECT_EQ(silent.ReadUntil("x", absl::ZeroDuration()), "");
  Client idle(server_->port());
  ASSERT_TRUE(idle.Send(Get("/hello")));
  idle.ReadUntil("hello ");
  idle.Forget();
  EXPECT_TRUE(idle.AwaitEof(absl::Seconds(5)));
  EXPECT_EQ(idle.ReadUntil("x", absl::ZeroDuration()), "");
}

TEST_F(HttpServerTest, BeyondTheConnectionCapANewConnectionGets503) {
  HttpServerOptions options;
  options.max_connections = 2;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  auto first = std::make_unique<Client>(server_->port());
  Client second(server_->port());
  ASSERT_TRUE(first->Send(Get("/hello")));
  ASSERT_TRUE(second.Send(Get("/hello")));
  first->ReadUntil("hello ");
  second.ReadUntil("hello ");
  Client third(server_->port());
  third.Send(Get("/hello"));
  const std::string refused = third.ReadUntil("}");
  EXPECT_TRUE(absl::StrContains(refused, "503")) << refused;
  EXPECT_TRUE(absl::StrContains(refused, "\"code\":\"UNAVAILABLE\""))
      << refused;
  EXPECT_TRUE(third.AwaitEof());
  // A closed connection makes room again.
  first.reset();
  const absl::Time until = absl::Now() + absl::Seconds(5);
  while (server_->connections() > 1 && absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  Client fourth(server_->port());
  ASSERT_TRUE(fourth.Send(Get("/hello?name=again")));
  EXPECT_TRUE(absl::StrContains(fourth.ReadUntil("hello again"), "200 OK"));
}

TEST_F(HttpServerTest, OversizedGarbageAndCrowdedRequestsAreRefusedAtOnce) {
  HttpServerOptions options;
  options.max_body_bytes = 1024;
  options.max_header_count = 4;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  {
    Client client(server_->port());
    // The head alone: 413 comes before any of the 10 MB is sent.
    ASSERT_TRUE(
        client.Send("POST /echo HTTP/1.1\r\nContent-Length: 10485760\r\n\r\n"));
    const std::string reply = client.ReadUntil("}", absl::Seconds(2));
    EXPECT_TRUE(absl::StrContains(reply, "413")) << reply;
    EXPECT_TRUE(absl::StrContains(reply, "larger than 1024 bytes")) << reply;
    // The client may go on sending for a moment without a reset.
    EXPECT_TRUE(client.Send(std::string(64 * 1024, 'x')));
    EXPECT_TRUE(client.AwaitEof());
  }
  {
    Client client(server_->port());
    ASSERT_TRUE(client.Send(std::string("\x00\xffGARBAGE\r\n\r\n", 13)));
    const std::string reply = client.ReadUntil("}");
    EXPECT_TRUE(absl::StrContains(reply, "400")) << reply;
    EXPECT_TRUE(absl::StrContains(reply, "INVALID_ARGUMENT")) << reply;
  }
  {
    Client client(server_->port());
    ASSERT_TRUE(client.Send(
        "GET /hello HTTP/1.1\r\nA: 1\r\nB: 2\r\nC: 3\r\nD: 4\r\nE: 5\r\n\r\n"));
    const std::string reply = client.ReadUntil("}");
    EXPECT_TRUE(absl::StrContains(reply, "431")) << reply;
    EXPECT_TRUE(absl::StrContains(reply, "5 header fields; at most 4"))
        << reply;
  }
}

TEST_F(HttpServerTest, ChunksWrittenFromAnotherThreadArriveInOrder) {
  ASSERT_NO_FATAL_FAILURE(Start());
  Client client(server_->port());
  ASSERT_TRUE(client.Send(Get("/stream")));
  const std::string reply = client.ReadUntil("0\r\n\r\n");
  EXPECT_TRUE(absl::StrContains(reply, "Transfer-Encoding: chunked")) << reply;
  EXPECT_TRUE(absl::StrContains(
      reply, "8\r\nchunk 0\n\r\n8\r\nchunk 1\n\r\n8\r\nchunk 2\n\r\n0\r\n\r\n"))
      << reply;
  // The connection serves the next request.
  client.Forget();
  ASSERT_TRUE(client.Send(Get("/hello?name=next")));
  EXPECT_TRUE(absl::StrContains(client.ReadUntil("hello next"), "200 OK"));
}

TEST_F(HttpServerTest, AClientThatLeavesMidStreamIsNoticedAtOnce) {
  ASSERT_NO_FATAL_FAILURE(Start());
  auto client = std::make_unique<Client>(server_->port());
  ASSERT_TRUE(client->Send(Get("/wait")));
  client->ReadUntil("first");
  client.reset();
  EXPECT_TRUE(gone_.WaitForNotificationWithTimeout(absl::Seconds(5)));
}

TEST_F(HttpServerTest, StopClosesOpenConnectionsAndReturns) {
  ASSERT_NO_FATAL_FAILURE(Start());
  Client idle(server_->port());
  ASSERT_TRUE(idle.Send(Get("/hello")));
  idle.ReadUntil("hello ");
  Client streaming(server_->port());
  ASSERT_TRUE(streaming.Send(Get("/wait")));
  streaming.ReadUntil("first");
  const absl::Time start = absl::Now();
  server_->Stop(absl::Milliseconds(200));
  EXPECT_LT(absl::Now() - start, absl::Seconds(3));
  EXPECT_TRUE(idle.AwaitEof(absl::Seconds(3)));
  EXPECT_TRUE(streaming.AwaitEof(absl::Seconds(3)));
  waiting_.reset();
}

}  // namespace
}  // namespace mugl::server
