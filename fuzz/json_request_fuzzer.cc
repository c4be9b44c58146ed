// Fuzzes the HTTP API's request path: a body as POST /v1/motions:generate
// receives it, through protobuf's JSON parser (unknown fields refused), the
// server's validation against a loaded model and, for requests it accepts,
// generation of their first motion, its Motion message and the fast JSON
// printer, whose text must read back as the very same message. The model is
// a small random checkpoint with the published architecture, built once.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include "fuzz/fuzz_json_body.h"
#include "fuzz/fuzz_model.h"
#include "model/generator.h"
#include "mugl/v1/motion.pb.h"
#include "server/core/proto_conversion.h"
#include "server/core/request_validation.h"
#include "server/http/http_json.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  mugl::fuzz::QuietProtobufLog();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mugl::v1::GenerateRequest request;
  if (!mugl::fuzz::ParseFuzzedJsonBody(data, size, &request)) return 0;
  const mugl::server::LoadedModel& model = mugl::fuzz::FuzzModel();
  mugl::server::RequestLimits limits;
  limits.max_count = 256;
  absl::StatusOr<mugl::server::GenerationRequest> valid =
      mugl::server::ValidateGenerateRequest(request, model, limits,
                                            [] { return uint64_t{7}; });
  if (!valid.ok()) {
    mugl::fuzz::CheckRefusal(valid.status());
    return 0;
  }
  absl::StatusOr<std::vector<mugl::Motion>> motions =
      model.generator->GenerateRequest(valid->class_id, valid->seed, 1,
                                       valid->viewpoint, valid->options);
  if (!motions.ok() || motions->size() != 1) std::abort();
  mugl::v1::Motion message;
  mugl::server::MotionToProto(motions->front(), model, valid->viewpoint,
                              valid->options, &message);
  std::string json;
  if (!mugl::server::PrintMotionJson(message, &json).ok()) std::abort();
  mugl::v1::Motion back;
  if (!mugl::server::ParseJsonBody(json, &back).ok() ||
      back.SerializeAsString() != message.SerializeAsString()) {
    std::abort();
  }
  return 0;
}
