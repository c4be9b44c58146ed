#include "tests/integration/integration_support.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "server/ops/log.h"

namespace mugl::testing {

server::ServerOptions TestServerOptions(const std::string& checkpoint) {
  server::ServerOptions options;
  options.address = "127.0.0.1:0";
  options.admin_address = "127.0.0.1:0";
  options.metrics_address = "127.0.0.1:0";
  options.checkpoint_path = checkpoint;
  options.registry.warmup_motions = 2;
  return options;
}

std::unique_ptr<server::MuglServer> StartServer(server::ServerOptions options) {
  absl::StatusOr<std::unique_ptr<server::MuglServer>> server =
      server::MuglServer::Start(std::move(options));
  EXPECT_TRUE(server.ok()) << server.status();
  if (!server.ok()) return nullptr;
  return std::move(*server);
}

std::shared_ptr<grpc::Channel> Connect(int port) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  return grpc::CreateCustomChannel(absl::StrCat("127.0.0.1:", port),
                                   grpc::InsecureChannelCredentials(), args);
}

StreamResult Generate(v1::MotionGenerator::Stub& stub,
                      const v1::GenerateRequest& request,
                      absl::Duration timeout) {
  grpc::ClientContext context;
  if (timeout > absl::ZeroDuration()) {
    context.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
  }
  StreamResult result;
  std::unique_ptr<grpc::ClientReader<v1::Motion>> reader =
      stub.Generate(&context, request);
  v1::Motion motion;
  while (reader->Read(&motion)) result.motions.push_back(motion);
  result.status = reader->Finish();
  return result;
}

v1::GenerateRequest MakeRequest(int class_id, int count, uint64_t seed) {
  v1::GenerateRequest request;
  request.set_class_id(class_id);
  request.set_count(count);
  request.set_seed(seed);
  return request;
}

grpc::Status LoadCheckpoint(v1::ModelAdmin::Stub& stub, const std::string& path,
                            const std::string& token, v1::ModelInfo* info) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(120));
  if (!token.empty()) {
    context.AddMetadata("authorization", absl::StrCat("Bearer ", token));
  }
  v1::LoadCheckpointRequest request;
  request.set_path(path);
  v1::ModelInfo ignored;
  return stub.LoadCheckpoint(&context, request, info ? info : &ignored);
}

absl::StatusOr<std::string> HttpGet(int port, const std::string& path,
                                    const std::string& host) {
  sockaddr_storage address{};
  socklen_t address_length = 0;
  auto* v4 = reinterpret_cast<sockaddr_in*>(&address);
  auto* v6 = reinterpret_cast<sockaddr_in6*>(&address);
  if (::inet_pton(AF_INET, host.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(static_cast<uint16_t>(port));
    address_length = sizeof(sockaddr_in);
  } else if (::inet_pton(AF_INET6, host.c_str(), &v6->sin6_addr) == 1) {
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(static_cast<uint16_t>(port));
    address_length = sizeof(sockaddr_in6);
  } else {
    return absl::InvalidArgumentError(absl::StrCat("bad host ", host));
  }
  const int fd = ::socket(address.ss_family, SOCK_STREAM, 0);
  if (fd < 0) return absl::InternalError("socket");
  timeval timeout{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof(timeout));
  if (::connect(fd, reinterpret_cast<sockaddr*>(&address), address_length) !=
      0) {
    ::close(fd);
    return absl::UnavailableError(
        absl::StrCat("cannot connect to ", host, " port ", port));
  }
  const std::string request =
      absl::StrCat("GET ", path, " HTTP/1.0\r\nHost: ", host, "\r\n\r\n");
  if (::send(fd, request.data(), request.size(), 0) !=
      static_cast<ssize_t>(request.size())) {
    ::close(fd);
    return absl::UnavailableError("send");
  }
  std::string response;
  char buffer[16384];
  while (response.size() < (64u << 20)) {
    const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
    if (n <= 0) break;
    response.append(buffer, static_cast<size_t>(n));
  }
  ::close(fd);
  const size_t body = response.find("\r\n\r\n");
  if (body == std::string::npos) return absl::DataLossError("no HTTP header");
  if (!absl::StartsWith(response, "HTTP/1.1 200") &&
      !absl::StartsWith(response, "HTTP/1.0 200")) {
    return absl::UnavailableError(response.substr(0, response.find("\r\n")));
  }
  std::string content = response.substr(body + 4);
  // civetweb may answer HTTP/1.0 requests with a chunked body.
  if (absl::StrContains(response.substr(0, body), "chunked")) {
    std::string dechunked;
    size_t at = 0;
    while (at < content.size()) {
      const size_t eol = content.find("\r\n", at);
      if (eol == std::string::npos) break;
      const size_t size = std::stoul(content.substr(at, eol - at), nullptr, 16);
      if (size == 0) break;
      dechunked.append(content, eol + 2, size);
      at = eol + 2 + size + 2;
    }
    content = dechunked;
  }
  return content;
}

double SampleValue(const std::string& scrape, const std::string& name,
                   const std::vector<std::string>& labels) {
  for (absl::string_view line : absl::StrSplit(scrape, '\n')) {
    if (line.empty() || line[0] == '#') continue;
    const size_t space = line.rfind(' ');
    if (space == absl::string_view::npos) continue;
    absl::string_view key = line.substr(0, space);
    const size_t brace = key.find('{');
    if (key.substr(0, brace) != name) continue;
    bool all = true;
    for (const std::string& label : labels) {
      if (brace == absl::string_view::npos ||
          !absl::StrContains(key.substr(brace), label)) {
        all = false;
      }
    }
    if (!all) continue;
    double value = 0;
    if (absl::SimpleAtod(line.substr(space + 1), &value)) return value;
  }
  return -1;
}

double AwaitSample(int metrics_port, const std::string& name,
                   const std::vector<std::string>& labels, double expected,
                   absl::Duration timeout) {
  const absl::Time until = absl::Now() + timeout;
  double value = -1;
  while (true) {
    absl::StatusOr<std::string> scrape = HttpGet(metrics_port, "/metrics");
    if (scrape.ok()) value = SampleValue(*scrape, name, labels);
    if (value == expected || absl::Now() >= until) return value;
    absl::SleepFor(absl::Milliseconds(20));
  }
}

namespace {

// The largest absolute difference of two float arrays, and where it is.
struct Difference {
  double value = 0;
  size_t at = 0;
  double a = 0, b = 0;
};

template <typename A, typename B>
Difference MaxDiff(const A& a, const B& b) {
  Difference worst;
  if (static_cast<size_t>(a.size()) != static_cast<size_t>(b.size())) {
    worst.value = INFINITY;
    return worst;
  }
  for (size_t i = 0; i < static_cast<size_t>(a.size()); ++i) {
    const double d = std::abs(static_cast<double>(a[i]) - b[i]);
    if (d > worst.value) worst = {d, i, static_cast<double>(a[i]), b[i]};
  }
  return worst;
}

void ExpectWithin(const char* what, const Difference& d, double tolerance) {
  EXPECT_LE(d.value, tolerance) << what << " differ most at value " << d.at
                                << ": streamed " << d.a << ", expected " << d.b;
}

}  // namespace

void ExpectMotionEquals(const v1::Motion& streamed, const Motion& expected,
                        double tolerance) {
  EXPECT_EQ(streamed.index(), expected.index);
  EXPECT_EQ(streamed.seed(), expected.seed);
  EXPECT_EQ(streamed.class_id(), expected.class_id);
  EXPECT_EQ(streamed.num_people(), expected.num_people);
  EXPECT_EQ(streamed.num_frames(), expected.num_frames);
  EXPECT_EQ(streamed.fps(), expected.fps);
  EXPECT_EQ(streamed.num_joints(), 24);
  EXPECT_EQ(streamed.frame() == v1::COORDINATE_FRAME_Y_UP_CENTERED,
            expected.frame == CoordinateFrame::kYUpCentered);
  EXPECT_EQ(streamed.joints_size(),
            expected.num_frames * expected.num_people * 24 * 3);
  EXPECT_EQ(streamed.trajectory_size(),
            expected.num_frames * expected.num_people * 3);
  ExpectWithin("joints", MaxDiff(streamed.joints(), expected.joints),
               tolerance);
  ExpectWithin("trajectory",
               MaxDiff(streamed.trajectory(), expected.trajectory), tolerance);
  ExpectWithin("rotations", MaxDiff(streamed.rotations(), expected.rotations),
               tolerance);
}

}  // namespace mugl::testing
