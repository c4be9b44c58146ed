// Helpers for integration tests: start a real MuglServer in-process on
// 127.0.0.1 port 0 (all three ports), talk to it with gRPC stubs, scrape its
// /metrics over plain HTTP with a tiny socket client, and compare streamed
// motions with the generator's. Thread-compatible; each helper is
// thread-safe on its own arguments.
#ifndef MUGL_TESTS_INTEGRATION_INTEGRATION_SUPPORT_H_
#define MUGL_TESTS_INTEGRATION_INTEGRATION_SUPPORT_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "motion/motion.h"
#include "mugl/v1/admin.grpc.pb.h"
#include "mugl/v1/motion.grpc.pb.h"
#include "server/server.h"

namespace mugl::testing {

// Options for a test server: every address on 127.0.0.1 port 0, a quick
// warm-up, and `checkpoint` (may be empty) loaded at start.
server::ServerOptions TestServerOptions(const std::string& checkpoint);

// Starts the server, failing the test (and returning null) on error.
std::unique_ptr<server::MuglServer> StartServer(server::ServerOptions options);

std::shared_ptr<grpc::Channel> Connect(int port);

// The outcome of one Generate call read to its end.
struct StreamResult {
  grpc::Status status;
  std::vector<v1::Motion> motions;
};

// Calls Generate and reads every motion. `timeout` zero: no deadline.
StreamResult Generate(v1::MotionGenerator::Stub& stub,
                      const v1::GenerateRequest& request,
                      absl::Duration timeout = absl::ZeroDuration());

// A request for `count` motions of class `class_id` with `seed`.
v1::GenerateRequest MakeRequest(int class_id, int count, uint64_t seed);

// Admin calls with an optional bearer token.
grpc::Status LoadCheckpoint(v1::ModelAdmin::Stub& stub, const std::string& path,
                            const std::string& token = "",
                            v1::ModelInfo* info = nullptr);

// HTTP GET http://<host>:<port><path>, host an IPv4 or IPv6 address; the
// body of a 200 response.
absl::StatusOr<std::string> HttpGet(int port, const std::string& path,
                                    const std::string& host = "127.0.0.1");

// The value of the sample `name{labels}` (labels as written by prometheus,
// e.g. `code="OK",method="Generate"`; in the exposition's label order, may be
// a subset given as comma-separated `key="value"` pairs) in a scrape; -1 if
// absent.
double SampleValue(const std::string& scrape, const std::string& name,
                   const std::vector<std::string>& labels = {});

// Scrapes /metrics on `metrics_port` until the sample equals `expected` or
// `timeout` passes; the last value read. (Servers record a call when it is
// done, which may be just after its client saw the status.)
double AwaitSample(int metrics_port, const std::string& name,
                   const std::vector<std::string>& labels, double expected,
                   absl::Duration timeout = absl::Seconds(5));

// How far a streamed motion may be from the generator's own (mugl-sample's):
// the same motion, decoded in another batch arrangement, differs only by
// float rounding in another order.
// - The published weights: 1e-5, the model's promise (model/generator.h;
//   2.6e-6 at most measured by tests/model/generator_test.cc).
// - Randomly initialised test networks: 1e-4. Their 6-D outputs are random,
//   unnormalised vector pairs; turning a nearly parallel pair into a rotation
//   magnifies a last-bit difference, and among the thousands of joint
//   rotations of a test some pairs are nearly parallel: measured up to
//   1.4e-5 in quaternions with gcc and 3.4e-5 in joints under TSan's clang
//   build. A wrong motion, option or batch mix-up differs by 1e-2 or more.
inline constexpr double kPublishedTolerance = 1e-5;
inline constexpr double kRandomNetworkTolerance = 1e-4;

// Expects a streamed motion to equal the generator's, field by field, arrays
// within `tolerance` (one of the above).
void ExpectMotionEquals(const v1::Motion& streamed, const Motion& expected,
                        double tolerance);

}  // namespace mugl::testing

#endif  // MUGL_TESTS_INTEGRATION_INTEGRATION_SUPPORT_H_
