#include "server/grpc/call_deadline.h"

#include <chrono>

#include "absl/time/clock.h"

namespace mugl::server {

absl::Time CallDeadline(const grpc::CallbackServerContext& context) {
  const auto deadline = context.deadline();
  if (deadline == std::chrono::system_clock::time_point::max()) {
    return absl::InfiniteFuture();
  }
  return absl::FromChrono(deadline);
}

absl::StatusCode CancellationCode(const grpc::CallbackServerContext& context) {
  return absl::Now() >= CallDeadline(context)
             ? absl::StatusCode::kDeadlineExceeded
             : absl::StatusCode::kCancelled;
}

}  // namespace mugl::server
