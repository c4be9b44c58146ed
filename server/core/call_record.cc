#include "server/core/call_record.h"

#include <array>
#include <string>

#include "absl/time/clock.h"

namespace mugl::server {

absl::string_view StatusCodeName(absl::StatusCode code) {
  // The names are made once: this runs for every call the server finishes.
  constexpr int kCodes =
      static_cast<int>(absl::StatusCode::kUnauthenticated) + 1;
  static const std::array<std::string, kCodes>* const kNames = [] {
    auto* names = new std::array<std::string, kCodes>;
    for (int i = 0; i < kCodes; ++i) {
      (*names)[i] = absl::StatusCodeToString(static_cast<absl::StatusCode>(i));
    }
    return names;
  }();
  const int value = static_cast<int>(code);
  if (value < 0 || value >= kCodes) return "UNKNOWN";
  return (*kNames)[value];
}

void RecordCall(ServerMetrics* metrics, absl::string_view protocol,
                absl::string_view method, absl::StatusCode code,
                absl::Time started) {
  if (metrics == nullptr) return;
  metrics->RecordRequest(protocol, kMotionServiceName, method,
                         StatusCodeName(code), absl::Now() - started);
}

}  // namespace mugl::server
