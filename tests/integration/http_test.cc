// The HTTP/JSON API against a real server on loopback (in-process, port 0):
// every endpoint, every error mapping, the framings, motions equal to gRPC's
// float for float, and the abuse cases (a reader that stops, a client that
// leaves mid-stream, a body too large), with cpp-httplib's client and raw
// sockets.
#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "motion/export/export_bundle.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "motion/export/file_stem.h"
#include "server/http/http_json.h"
#include "server/server.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

constexpr char kGeneratePath[] = "/v1/motions:generate";

class HttpTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> path = RandomCheckpointFile("http-v1", 43);
    ASSERT_TRUE(path.ok()) << path.status();
    path_ = *path;
  }
  server::ServerOptions Options(const std::string& checkpoint) {
    server::ServerOptions options = TestServerOptions(checkpoint);
    options.http_address = "127.0.0.1:0";
    options.http.threads = 2;
    return options;
  }
  void Start(server::ServerOptions options) {
    server_ = StartServer(std::move(options));
    ASSERT_NE(server_, nullptr);
    ASSERT_GT(server_->http_port(), 0);
    stub_ = v1::MotionGenerator::NewStub(Connect(server_->port()));
  }
  std::unique_ptr<httplib::Client> Client() {
    auto client =
        std::make_unique<httplib::Client>("127.0.0.1", server_->http_port());
    client->set_read_timeout(30, 0);
    return client;
  }
  httplib::Result Post(const std::string& body,
                       const std::string& path = kGeneratePath,
                       const httplib::Headers& headers = {}) {
    return Client()->Post(path.c_str(), headers, body, "application/json");
  }
  double Metric(const std::string& name,
                const std::vector<std::string>& labels = {}) {
    absl::StatusOr<std::string> body =
        HttpGet(server_->metrics_port(), "/metrics");
    EXPECT_TRUE(body.ok()) << body.status();
    return body.ok() ? SampleValue(*body, name, labels) : -1;
  }

  std::string path_;
  std::unique_ptr<server::MuglServer> server_;
  std::unique_ptr<v1::MotionGenerator::Stub> stub_;
};

// The motions of an NDJSON body; fails the test on a line that is not one.
std::vector<v1::Motion> ParseNdjson(const std::string& body) {
  std::vector<v1::Motion> motions;
  for (absl::string_view line : absl::StrSplit(body, '\n', absl::SkipEmpty())) {
    v1::Motion motion;
    const absl::Status status = server::ParseJsonBody(line, &motion);
    EXPECT_TRUE(status.ok()) << status << " in " << line.substr(0, 200);
    motions.push_back(std::move(motion));
  }
  return motions;
}

void ExpectSameMotion(const v1::Motion& http, const v1::Motion& grpc) {
  // Float for float: the JSON text reads back as the very same message.
  EXPECT_EQ(http.SerializeAsString(), grpc.SerializeAsString())
      << "index " << grpc.index();
}

// {"code": ..., "message": ...} of an error response.
std::pair<std::string, std::string> ErrorOf(const std::string& body) {
  v1::Action scratch;  // any message would do; parse by hand instead
  const size_t code_at = body.find("\"code\":\"");
  const size_t message_at = body.find("\"message\":\"");
  if (code_at == std::string::npos || message_at == std::string::npos) {
    return {"", body};
  }
  const size_t code_start = code_at + 8;
  const std::string code =
      body.substr(code_start, body.find('"', code_start) - code_start);
  const size_t message_start = message_at + 11;
  return {code, body.substr(message_start, body.rfind('"') - message_start)};
}

TEST_F(HttpTest, HealthReadinessActionsAndModelMatchGrpc) {
  ASSERT_NO_FATAL_FAILURE(Start(Options(path_)));
  auto client = Client();
  httplib::Result live = client->Get("/healthz");
  ASSERT_TRUE(live);
  EXPECT_EQ(live->status, 200);
  httplib::Result ready = client->Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200) << ready->body;

  httplib::Result actions = client->Get("/v1/actions");
  ASSERT_TRUE(actions);
  ASSERT_EQ(actions->status, 200) << actions->body;
  EXPECT_EQ(actions->get_header_value("Content-Type"), "application/json");
  v1::ListActionsResponse http_actions;
  ASSERT_TRUE(server::ParseJsonBody(actions->body, &http_actions).ok());
  v1::ListActionsResponse grpc_actions;
  {
    grpc::ClientContext context;
    ASSERT_TRUE(stub_->ListActions(&context, {}, &grpc_actions).ok());
  }
  EXPECT_EQ(http_actions.SerializeAsString(), grpc_actions.SerializeAsString());
  EXPECT_EQ(http_actions.actions_size(), 120);
  // Primitive fields are always printed: action 0 has "id":0.
  EXPECT_TRUE(absl::StrContains(actions->body, "{\"id\":0,")) << actions->body;

  httplib::Result model = client->Get("/v1/model");
  ASSERT_TRUE(model);
  ASSERT_EQ(model->status, 200) << model->body;
  v1::ModelInfo http_info;
  ASSERT_TRUE(server::ParseJsonBody(model->body, &http_info).ok());
  v1::ModelInfo grpc_info;
  {
    grpc::ClientContext context;
    ASSERT_TRUE(stub_->GetModelInfo(&context, {}, &grpc_info).ok());
  }
  EXPECT_EQ(http_info.SerializeAsString(), grpc_info.SerializeAsString());

  EXPECT_EQ(
      Metric("mugl_requests_total",
             {"protocol=\"http\"", "method=\"ListActions\"", "code=\"OK\""}),
      1);
  EXPECT_EQ(
      Metric("mugl_requests_total",
             {"protocol=\"grpc\"", "method=\"ListActions\"", "code=\"OK\""}),
      1);
}

TEST_F(HttpTest, MotionsEqualGrpcFloatForFloatInEveryFraming) {
  ASSERT_NO_FATAL_FAILURE(Start(Options(path_)));
  v1::GenerateRequest request = MakeRequest(55, 3, 1234);  // two people
  request.set_include_rotations(true);
  request.set_viewpoint(1);
  const StreamResult grpc = Generate(*stub_, request);
  ASSERT_TRUE(grpc.status.ok()) << grpc.status.error_message();
  ASSERT_EQ(grpc.motions.size(), 3u);

  // lowerCamel and proto field names alike.
  for (const std::string& body :
       {std::string("{\"classId\":55,\"count\":3,\"seed\":\"1234\","
                    "\"viewpoint\":1,\"includeRotations\":true}"),
        std::string("{\"class_id\":55,\"count\":3,\"seed\":1234,"
                    "\"viewpoint\":1,\"include_rotations\":true}")}) {
    httplib::Result res = Post(body);
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "application/x-ndjson");
    const std::vector<v1::Motion> motions = ParseNdjson(res->body);
    ASSERT_EQ(motions.size(), 3u);
    for (int i = 0; i < 3; ++i) ExpectSameMotion(motions[i], grpc.motions[i]);
  }

  // Server-Sent Events: motion events, then the end event.
  {
    httplib::Result res = Post(
        "{\"classId\":55,\"count\":3,\"seed\":\"1234\",\"viewpoint\":1,"
        "\"includeRotations\":true}",
        kGeneratePath, {{"Accept", "text/event-stream"}});
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "text/event-stream");
    std::vector<std::string> events =
        absl::StrSplit(res->body, "\n\n", absl::SkipEmpty());
    ASSERT_EQ(events.size(), 4u);
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(absl::StartsWith(events[i], "event: motion\ndata: "));
      v1::Motion motion;
      ASSERT_TRUE(server::ParseJsonBody(events[i].substr(20), &motion).ok());
      ExpectSameMotion(motion, grpc.motions[i]);
    }
    EXPECT_EQ(events[3], "event: end\ndata: {}");
  }

  // Length-delimited protobuf.
  {
    httplib::Result res = Post(
        "{\"classId\":55,\"count\":3,\"seed\":\"1234\",\"viewpoint\":1,"
        "\"includeRotations\":true}",
        kGeneratePath, {{"Accept", "application/x-protobuf"}});
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "application/x-protobuf");
    google::protobuf::io::CodedInputStream input(
        reinterpret_cast<const uint8_t*>(res->body.data()),
        static_cast<int>(res->body.size()));
    for (int i = 0; i < 3; ++i) {
      uint32_t size = 0;
      ASSERT_TRUE(input.ReadVarint32(&size));
      ASSERT_GT(size, 0u);
      std::string bytes;
      ASSERT_TRUE(input.ReadString(&bytes, static_cast<int>(size)));
      v1::Motion motion;
      ASSERT_TRUE(motion.ParseFromString(bytes));
      ExpectSameMotion(motion, grpc.motions[i]);
    }
    EXPECT_EQ(input.CurrentPosition(), static_cast<int>(res->body.size()));
  }
  EXPECT_EQ(Metric("mugl_requests_total",
                   {"protocol=\"http\"", "method=\"Generate\"", "code=\"OK\""}),
            4);
}

TEST_F(HttpTest, ErrorsBeforeTheFirstMotionAreHttpStatusesWithJson) {
  server::ServerOptions options = Options(path_);
  options.max_receive_message_bytes = 4096;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  struct Case {
    std::string body;
    int status;
    std::string code;
    std::string message_part;
  };
  const Case cases[] = {
      {"{\"classId\":1,\"count\":0}", 400, "INVALID_ARGUMENT",
       "count: 0 is out of range [1, 256]"},
      {"{\"className\":\"no such class\"}", 400, "INVALID_ARGUMENT",
       "class_name: unknown class"},
      {"{\"classId\":1,\"colour\":\"red\"}", 400, "INVALID_ARGUMENT", "colour"},
      {"{\"classId\":1,", 400, "INVALID_ARGUMENT", "body: not a valid"},
      {"[1,2,3]", 400, "INVALID_ARGUMENT", "body: not a valid"},
      {"{\"classId\":\"one\"}", 400, "INVALID_ARGUMENT", "body: not a valid"},
      {"{\"classId\":1,\"count\":1,\"viewpoint\":99}", 400, "INVALID_ARGUMENT",
       "viewpoint"},
      {std::string(5000, ' '), 413, "RESOURCE_EXHAUSTED",
       "body: larger than 4096 bytes"},
  };
  for (const Case& c : cases) {
    httplib::Result res = Post(c.body);
    ASSERT_TRUE(res) << c.body;
    EXPECT_EQ(res->status, c.status) << c.body << " -> " << res->body;
    EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
    const auto [code, message] = ErrorOf(res->body);
    EXPECT_EQ(code, c.code) << res->body;
    EXPECT_TRUE(absl::StrContains(message, c.message_part)) << res->body;
  }
  // The whole error object for the example.
  httplib::Result count0 = Post("{\"classId\":1,\"count\":0}");
  ASSERT_TRUE(count0);
  EXPECT_EQ(count0->body,
            "{\"code\":\"INVALID_ARGUMENT\",\"message\":\"count: 0 is out of "
            "range [1, 256]\"}");

  auto client = Client();
  httplib::Result form = client->Post(kGeneratePath, "{\"classId\":1}",
                                      "application/x-www-form-urlencoded");
  ASSERT_TRUE(form);
  EXPECT_EQ(form->status, 415);
  EXPECT_TRUE(absl::StrContains(form->body, "must be application/json"))
      << form->body;
  httplib::Result missing = client->Get("/v1/nothing");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_EQ(ErrorOf(missing->body).first, "NOT_FOUND");
  httplib::Result bad_timeout =
      Post("{\"classId\":1}", absl::StrCat(kGeneratePath, "?timeout=soon"));
  ASSERT_TRUE(bad_timeout);
  EXPECT_EQ(bad_timeout->status, 400);
  EXPECT_TRUE(absl::StrContains(bad_timeout->body, "timeout: \\\"soon\\\""))
      << bad_timeout->body;
  // Too many header fields.
  httplib::Headers many;
  for (int i = 0; i < 80; ++i) many.emplace(absl::StrCat("X-Field-", i), "1");
  httplib::Result headers = Post("{\"classId\":1}", kGeneratePath, many);
  ASSERT_TRUE(headers);
  EXPECT_EQ(headers->status, 431);
  EXPECT_EQ(ErrorOf(headers->body).first, "RESOURCE_EXHAUSTED");

  // The server kept serving through all of it.
  httplib::Result fine = Post("{\"classId\":1,\"count\":2}");
  ASSERT_TRUE(fine);
  EXPECT_EQ(fine->status, 200);
  EXPECT_EQ(ParseNdjson(fine->body).size(), 2u);
  EXPECT_GE(
      Metric("mugl_requests_total", {"protocol=\"http\"", "method=\"Generate\"",
                                     "code=\"INVALID_ARGUMENT\""}),
      8);
}

TEST_F(HttpTest, UnavailableBusyDeadlineAndInternalMapToTheirStatuses) {
  // No model: 503 with Retry-After; not ready.
  {
    ASSERT_NO_FATAL_FAILURE(Start(Options("")));
    httplib::Result res = Post("{\"classId\":1}");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 503);
    EXPECT_EQ(res->get_header_value("Retry-After"), "1");
    EXPECT_EQ(ErrorOf(res->body).first, "UNAVAILABLE");
    httplib::Result ready = Client()->Get("/readyz");
    ASSERT_TRUE(ready);
    EXPECT_EQ(ready->status, 503);
    httplib::Result actions = Client()->Get("/v1/actions");
    ASSERT_TRUE(actions);
    EXPECT_EQ(actions->status, 503);
    server_.reset();
  }
  // A full queue: 429 with Retry-After.
  {
    server::ServerOptions options = Options(path_);
    options.scheduler.max_queued_motions = 4;
    ASSERT_NO_FATAL_FAILURE(Start(options));
    httplib::Result res = Post("{\"classId\":1,\"count\":8}");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 429) << res->body;
    EXPECT_EQ(res->get_header_value("Retry-After"), "1");
    EXPECT_EQ(ErrorOf(res->body).first, "RESOURCE_EXHAUSTED");
    server_.reset();
  }
  // A deadline that passes while queued: 504, by parameter and by header.
  {
    server::ServerOptions options = Options(path_);
    absl::Notification release;
    options.scheduler.model_call = [&release](
                                       const server::LoadedModel& model,
                                       absl::Span<const MotionSpec> specs)
        -> absl::StatusOr<std::vector<Motion>> {
      release.WaitForNotificationWithTimeout(absl::Seconds(10));
      return model.generator->Generate(specs);
    };
    options.registry.warmup_motions = 0;
    ASSERT_NO_FATAL_FAILURE(Start(options));
    httplib::Result by_parameter =
        Post("{\"classId\":1,\"count\":1}",
             absl::StrCat(kGeneratePath, "?timeout=200ms"));
    ASSERT_TRUE(by_parameter);
    EXPECT_EQ(by_parameter->status, 504) << by_parameter->body;
    EXPECT_EQ(ErrorOf(by_parameter->body).first, "DEADLINE_EXCEEDED");
    httplib::Result by_header =
        Post("{\"classId\":1,\"count\":1}", kGeneratePath,
             {{"Request-Timeout", "0.2"}});
    ASSERT_TRUE(by_header);
    EXPECT_EQ(by_header->status, 504) << by_header->body;
    release.Notify();
    server_.reset();
  }
  // The model fails: 500 before the first motion; after it, a last error
  // line.
  {
    server::ServerOptions options = Options(path_);
    options.scheduler.max_batch_size = 2;
    options.scheduler.max_motions_ahead_per_call = 2;
    auto calls = std::make_shared<std::atomic<int>>(0);
    options.scheduler.model_call = [calls](const server::LoadedModel& model,
                                           absl::Span<const MotionSpec> specs)
        -> absl::StatusOr<std::vector<Motion>> {
      // Batches of class 7 fail from the second one on; class 8 always.
      if (specs[0].class_id == 8 ||
          (specs[0].class_id == 7 && calls->fetch_add(1) >= 1)) {
        return absl::InternalError("the model broke");
      }
      return model.generator->Generate(specs);
    };
    options.registry.warmup_motions = 0;
    ASSERT_NO_FATAL_FAILURE(Start(options));
    httplib::Result before = Post("{\"classId\":8,\"count\":4}");
    ASSERT_TRUE(before);
    EXPECT_EQ(before->status, 500) << before->body;
    EXPECT_EQ(ErrorOf(before->body),
              std::make_pair(std::string("INTERNAL"),
                             std::string("the model failed: the model broke")));
    httplib::Result during = Post("{\"classId\":7,\"count\":6}");
    ASSERT_TRUE(during);
    EXPECT_EQ(during->status, 200);
    std::vector<std::string> lines =
        absl::StrSplit(during->body, '\n', absl::SkipEmpty());
    ASSERT_EQ(lines.size(), 3u) << during->body.substr(0, 300);
    EXPECT_EQ(lines[2],
              "{\"error\":{\"code\":\"INTERNAL\",\"message\":\"the model "
              "failed: the model "
              "broke\"}}");
    EXPECT_EQ(ParseNdjson(lines[0] + "\n" + lines[1]).size(), 2u);
  }
}

TEST_F(HttpTest, ExportsAreTheFilesOfTheExporters) {
  ASSERT_NO_FATAL_FAILURE(Start(Options(path_)));
  const std::string body =
      "{\"classId\":55,\"count\":3,\"seed\":\"21\","
      "\"includeRotations\":true}";
  // The same motions from the server's own generator (one batch of the
  // three, as the server makes it), written by the exporters here.
  const std::shared_ptr<const server::LoadedModel> model =
      server_->registry().Current();
  ASSERT_NE(model, nullptr);
  OutputOptions options;
  options.include_rotations = true;
  absl::StatusOr<std::vector<Motion>> motions =
      model->generator->GenerateRequest(55, 21, 3, 0, options);
  ASSERT_TRUE(motions.ok()) << motions.status();
  absl::StatusOr<ExportContext> context =
      ExportContextFromManifest(model->manifest());
  ASSERT_TRUE(context.ok());

  for (const char* format :
       {"json", "npz", "bvh", "html", "gltf", "glb", "smplx"}) {
    SCOPED_TRACE(format);
    absl::StatusOr<ExportFormat> parsed = ParseExportFormat(format);
    ASSERT_TRUE(parsed.ok());
    // Motion 1 alone.
    httplib::Result one = Post(
        body, absl::StrCat("/v1/motions:export?format=", format, "&index=1"));
    ASSERT_TRUE(one);
    ASSERT_EQ(one->status, 200) << one->body.substr(0, 300);
    absl::StatusOr<std::vector<ExportFile>> expected = RenderExportFiles(
        absl::MakeConstSpan(&(*motions)[1], 1), *parsed, *context);
    ASSERT_TRUE(expected.ok()) << expected.status();
    absl::StatusOr<ExportFile> bundle = BundleExportFiles(
        *expected,
        ArchiveFileStem(absl::MakeConstSpan(&(*motions)[1], 1), *context));
    ASSERT_TRUE(bundle.ok());
    EXPECT_EQ(one->get_header_value("Content-Disposition"),
              absl::StrCat("attachment; filename=\"", bundle->name, "\""));
    EXPECT_EQ(one->get_header_value("Content-Type"), bundle->media_type);
    EXPECT_TRUE(one->body == bundle->bytes) << "motion 1 differs";
    // All three: one zip (or the one npz).
    httplib::Result all =
        Post(body, absl::StrCat("/v1/motions:export?format=", format));
    ASSERT_TRUE(all);
    ASSERT_EQ(all->status, 200);
    expected = RenderExportFiles(*motions, *parsed, *context);
    ASSERT_TRUE(expected.ok());
    bundle = BundleExportFiles(*expected, ArchiveFileStem(*motions, *context));
    ASSERT_TRUE(bundle.ok());
    EXPECT_TRUE(all->body == bundle->bytes) << "all motions differ";
  }
  {
    // SMPL-X with SMPL-X's own y up.
    httplib::Result y =
        Post(body, "/v1/motions:export?format=smplx&up=y&index=0");
    ASSERT_TRUE(y);
    ASSERT_EQ(y->status, 200) << y->body.substr(0, 300);
    ExportContext y_context = *context;
    y_context.smplx_up = SmplxUpAxis::kY;
    const absl::Span<const Motion> first =
        absl::MakeConstSpan(&(*motions)[0], 1);
    absl::StatusOr<std::vector<ExportFile>> expected =
        RenderExportFiles(first, ExportFormat::kSmplx, y_context);
    ASSERT_TRUE(expected.ok()) << expected.status();
    absl::StatusOr<ExportFile> bundle =
        BundleExportFiles(*expected, ArchiveFileStem(first, y_context));
    ASSERT_TRUE(bundle.ok());
    EXPECT_TRUE(y->body == bundle->bytes) << "up=y differs";
  }
  // Refusals: a format, an index, BVH without rotations.
  struct Case {
    std::string path, body;
    int status;
    std::string part;
  };
  const Case refusals[] = {
      {"/v1/motions:export", body, 400, "format: give"},
      {"/v1/motions:export?format=gif", body, 400, "unknown export format"},
      {"/v1/motions:export?format=json&index=3", body, 400,
       "index: 3 is not below count 3"},
      {"/v1/motions:export?format=json&index=-1", body, 400, "index"},
      {"/v1/motions:export?format=bvh", "{\"classId\":55,\"count\":1}", 412,
       "BVH needs the joint rotations"},
      {"/v1/motions:export?format=smplx", "{\"classId\":55,\"count\":1}", 412,
       "SMPL-X needs the joint rotations"},
      {"/v1/motions:export?format=smplx&up=x", body, 400, "is not an up axis"},
      {"/v1/motions:export?format=json&up=y", body, 400,
       "only format=smplx has an up axis"},
  };
  for (const Case& c : refusals) {
    httplib::Result res = Post(c.body, c.path);
    ASSERT_TRUE(res) << c.path;
    EXPECT_EQ(res->status, c.status) << c.path << " " << res->body;
    EXPECT_TRUE(absl::StrContains(res->body, c.part)) << res->body;
  }
  EXPECT_EQ(Metric("mugl_requests_total",
                   {"protocol=\"http\"", "method=\"Export\"", "code=\"OK\""}),
            15);  // two per format, and SMPL-X's up=y
}

// A raw HTTP/1.1 connection to the server: for readers that misbehave.
class RawConnection {
 public:
  explicit RawConnection(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    int small = 16 * 1024;  // a small receive buffer fills fast
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&address),
                           sizeof(address)) == 0;
  }
  ~RawConnection() { Close(); }
  bool connected() const { return connected_; }
  bool Send(const std::string& body) {
    const std::string request = absl::StrCat(
        "POST /v1/motions:generate HTTP/1.1\r\nHost: 127.0.0.1\r\n"
        "Content-Type: application/json\r\nContent-Length: ",
        body.size(), "\r\n\r\n", body);
    return ::send(fd_, request.data(), request.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(request.size());
  }
  // Reads until `text` has been received (or 10 s).
  bool ReadUntil(const std::string& text) {
    const absl::Time until = absl::Now() + absl::Seconds(10);
    timeval timeout{1, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
    char buffer[4096];
    while (!absl::StrContains(received_, text) && absl::Now() < until) {
      const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
      if (n == 0) return false;
      if (n > 0) received_.append(buffer, static_cast<size_t>(n));
    }
    return absl::StrContains(received_, text);
  }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  std::string received_;
};

TEST_F(HttpTest, AClientThatLeavesMidStreamStopsItsWork) {
  server::ServerOptions options = Options(path_);
  options.scheduler.max_motions_ahead_per_call = 4;
  options.scheduler.max_batch_size = 4;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  constexpr int kCount = 256;
  {
    RawConnection connection(server_->http_port());
    ASSERT_TRUE(connection.connected());
    ASSERT_TRUE(connection.Send(
        absl::StrCat("{\"classId\":19,\"count\":", kCount,
                     ",\"upsample\":true,\"includeRotations\":true}")));
    ASSERT_TRUE(connection.ReadUntil("\"index\":\"1\""));
  }  // closed
  // The call ends (CANCELLED) and its work stops well short of the count.
  EXPECT_EQ(AwaitSample(server_->metrics_port(), "mugl_requests_total",
                        {"protocol=\"http\"", "code=\"CANCELLED\""}, 1,
                        absl::Seconds(20)),
            1);
  EXPECT_EQ(
      AwaitSample(server_->metrics_port(), "mugl_active_generate_calls", {}, 0),
      0);
  EXPECT_EQ(server_->scheduler().outstanding_motions(), 0);
  EXPECT_LT(Metric("mugl_motions_generated_total"), kCount);
  // And the server serves the next client.
  httplib::Result next = Post("{\"classId\":1,\"count\":2}");
  ASSERT_TRUE(next);
  EXPECT_EQ(next->status, 200);
}

TEST_F(HttpTest, AReaderThatStopsReadingIsDroppedAndHoldsNobodyUp) {
  server::ServerOptions options = Options(path_);
  options.scheduler.max_motions_ahead_per_call = 4;
  options.scheduler.stall_timeout = absl::Seconds(1);
  ASSERT_NO_FATAL_FAILURE(Start(options));
  constexpr int kCount = 256;
  RawConnection stalled(server_->http_port());
  ASSERT_TRUE(stalled.connected());
  ASSERT_TRUE(stalled.Send(
      absl::StrCat("{\"classId\":19,\"count\":", kCount,
                   ",\"upsample\":true,\"includeRotations\":true}")));
  // Nobody waits for it meanwhile.
  const absl::Time started = absl::Now();
  httplib::Result other = Post("{\"classId\":1,\"count\":3}");
  ASSERT_TRUE(other);
  EXPECT_EQ(other->status, 200);
  EXPECT_EQ(ParseNdjson(other->body).size(), 3u);
  EXPECT_LT(absl::Now() - started, absl::Seconds(5));
  // The stalled call is dropped within the stall timeout (plus slack), and
  // generation stopped a window ahead of what its socket took.
  EXPECT_EQ(AwaitSample(server_->metrics_port(), "mugl_active_generate_calls",
                        {}, 0, absl::Seconds(20)),
            0);
  EXPECT_EQ(server_->scheduler().outstanding_motions(), 0);
  EXPECT_LT(Metric("mugl_motions_generated_total"), kCount + 3);
  EXPECT_EQ(Metric("mugl_requests_total",
                   {"protocol=\"http\"", "method=\"Generate\"", "code=\"OK\""}),
            1);
}

TEST_F(HttpTest, DrainingFinishesStreamsInProgressAndRefusesNewOnes) {
  server::ServerOptions options = Options(path_);
  options.drain_linger = absl::Milliseconds(100);
  absl::Notification in_model, release;
  options.scheduler.model_call = [&](const server::LoadedModel& model,
                                     absl::Span<const MotionSpec> specs)
      -> absl::StatusOr<std::vector<Motion>> {
    if (specs[0].class_id == 9 && !in_model.HasBeenNotified()) {
      in_model.Notify();
      release.WaitForNotificationWithTimeout(absl::Seconds(10));
    }
    return model.generator->Generate(specs);
  };
  options.registry.warmup_motions = 0;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  int in_progress_status = 0;
  std::string in_progress_body;
  std::thread call([&] {
    httplib::Result res = Post("{\"classId\":9,\"count\":3}");
    in_progress_status = res ? res->status : -1;
    if (res) in_progress_body = res->body;
  });
  ASSERT_TRUE(in_model.WaitForNotificationWithTimeout(absl::Seconds(10)));
  std::thread shutdown([&] { server_->Shutdown(absl::Seconds(10)); });
  // Draining: not ready, new calls refused.
  const absl::Time until = absl::Now() + absl::Seconds(5);
  int ready_status = 0;
  while (absl::Now() < until) {
    httplib::Result ready = Client()->Get("/readyz");
    ready_status = ready ? ready->status : -1;
    if (ready_status == 503) break;
    absl::SleepFor(absl::Milliseconds(10));
  }
  EXPECT_EQ(ready_status, 503);
  httplib::Result refused = Post("{\"classId\":1}");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 503);
  EXPECT_TRUE(absl::StrContains(refused->body, "draining")) << refused->body;
  release.Notify();
  call.join();
  shutdown.join();
  EXPECT_EQ(in_progress_status, 200);
  EXPECT_EQ(ParseNdjson(in_progress_body).size(), 3u);
}

}  // namespace
}  // namespace mugl::testing
