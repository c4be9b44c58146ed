#include "client/loadgen/grpc_transport.h"

#include <utility>

#include "client/loadgen/generate_call.h"

namespace mugl::loadgen {

GrpcTransport::GrpcTransport(
    const std::vector<std::vector<std::shared_ptr<grpc::Channel>>>& channels) {
  for (const auto& target : channels) {
    std::vector<std::unique_ptr<v1::MotionGenerator::Stub>> stubs;
    for (const std::shared_ptr<grpc::Channel>& channel : target) {
      stubs.push_back(v1::MotionGenerator::NewStub(channel));
    }
    stubs_.push_back(std::move(stubs));
  }
}

void GrpcTransport::StartAttempt(int target, int64_t connection_hint,
                                 const v1::GenerateRequest& request,
                                 absl::Duration deadline, RequestRecord* record,
                                 DoneCallback done) {
  const auto& stubs = stubs_[target];
  const size_t connection = static_cast<size_t>(connection_hint) % stubs.size();
  GenerateCall::Start(stubs[connection].get(), request, deadline, record,
                      std::move(done));
}

}  // namespace mugl::loadgen
