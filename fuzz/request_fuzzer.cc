// Fuzzes the request path a client controls: GenerateRequest bytes as gRPC
// hands them to the server (protobuf parsing), the server's validation
// against a loaded model, and, for requests it accepts, generation of their
// first motion and its conversion to the Motion message that is streamed
// back. The model is a small random checkpoint with the published
// architecture, built once.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>

#include "fuzz/fuzz_model.h"
#include "model/generator.h"
#include "mugl/v1/motion.pb.h"
#include "server/core/proto_conversion.h"
#include "server/core/request_validation.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  mugl::fuzz::QuietProtobufLog();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mugl::v1::GenerateRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  const mugl::server::LoadedModel& model = mugl::fuzz::FuzzModel();
  mugl::server::RequestLimits limits;
  limits.max_count = 256;
  absl::StatusOr<mugl::server::GenerationRequest> valid =
      mugl::server::ValidateGenerateRequest(request, model, limits,
                                            [] { return uint64_t{7}; });
  if (!valid.ok()) {
    // A refusal always names its field.
    if (valid.status().code() != absl::StatusCode::kInvalidArgument ||
        valid.status().message().empty()) {
      std::abort();
    }
    return 0;
  }
  if (valid->count < 1 || valid->count > limits.max_count || valid->seed == 0) {
    std::abort();
  }
  absl::StatusOr<std::vector<mugl::Motion>> motions =
      model.generator->GenerateRequest(valid->class_id, valid->seed, 1,
                                       valid->viewpoint, valid->options);
  if (!motions.ok() || motions->size() != 1) std::abort();
  mugl::v1::Motion message;
  mugl::server::MotionToProto(motions->front(), model, valid->viewpoint,
                              valid->options, &message);
  if (message.ByteSizeLong() == 0) std::abort();
  return 0;
}
