#include "client/loadgen/http_transport.h"

#include <memory>
#include <utility>

#include "absl/strings/str_cat.h"

namespace mugl::loadgen {

HttpTransport::HttpTransport(std::vector<std::string> targets,
                             HttpFraming framing, int workers)
    : targets_(std::move(targets)), framing_(framing) {
  for (int i = 0; i < workers; ++i) workers_.emplace_back([this] { Work(); });
}

HttpTransport::~HttpTransport() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
  }
  for (std::thread& worker : workers_) worker.join();
}

void HttpTransport::StartAttempt(int target, int64_t /*connection_hint*/,
                                 const v1::GenerateRequest& request,
                                 absl::Duration deadline, RequestRecord* record,
                                 DoneCallback done) {
  absl::MutexLock lock(&mu_);
  queue_.push_back(Attempt{target, request, deadline, record, std::move(done)});
}

void HttpTransport::Work() {
  // This worker's connection to each target, opened on first use and kept
  // alive (cpp-httplib reconnects when the server has closed it).
  std::vector<std::unique_ptr<httplib::Client>> clients(targets_.size());
  for (;;) {
    Attempt attempt;
    {
      absl::MutexLock lock(&mu_);
      mu_.Await(absl::Condition(
          +[](HttpTransport* t) ABSL_EXCLUSIVE_LOCKS_REQUIRED(t->mu_) {
            return t->stopping_ || !t->queue_.empty();
          },
          this));
      if (queue_.empty()) return;  // stopping, nothing left
      attempt = std::move(queue_.front());
      queue_.pop_front();
    }
    std::unique_ptr<httplib::Client>& client = clients[attempt.target];
    if (client == nullptr) {
      client = std::make_unique<httplib::Client>(
          absl::StrCat("http://", targets_[attempt.target]));
      client->set_keep_alive(true);
      // Small writes (the request's headers, then its body) must not wait
      // for the server's delayed ACK (Nagle): 40 ms a request on Linux.
      client->set_tcp_nodelay(true);
      client->set_decompress(false);
    }
    const grpc::Status status = RunHttpAttempt(
        *client, framing_, attempt.request, attempt.deadline, attempt.record);
    attempt.done(attempt.record, status);
  }
}

}  // namespace mugl::loadgen
