// The HTTP/1.1 transport of a load run: a fixed set of worker threads, each
// with one keep-alive cpp-httplib connection per target, taking attempts
// from a queue and running them (http_call.h). An HTTP/1.1 connection
// carries one stream at a time, so the workers bound the calls in flight:
// give as many as the load needs (closed loop: the concurrency). An attempt
// waiting for a free worker waits in the queue; that time counts in its
// latency, which the runner measures from the request's scheduled start.
//
// Who may call it: mugl_loadgen_main.cc, LoadRunner and tests.
// StartAttempt is thread-safe; the destructor joins the workers (no attempt
// may be in flight then: a runner's Run has returned).
#ifndef MUGL_CLIENT_LOADGEN_HTTP_TRANSPORT_H_
#define MUGL_CLIENT_LOADGEN_HTTP_TRANSPORT_H_

#include <deque>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "client/loadgen/call_transport.h"
#include "client/loadgen/http_call.h"

namespace mugl::loadgen {

class HttpTransport final : public CallTransport {
 public:
  // `targets` are host:port; `workers` >= 1.
  HttpTransport(std::vector<std::string> targets, HttpFraming framing,
                int workers);
  ~HttpTransport() override;
  HttpTransport(const HttpTransport&) = delete;
  HttpTransport& operator=(const HttpTransport&) = delete;

  // `connection_hint` is ignored: whichever worker is free runs it.
  void StartAttempt(int target, int64_t connection_hint,
                    const v1::GenerateRequest& request, absl::Duration deadline,
                    RequestRecord* record, DoneCallback done) override;

 private:
  struct Attempt {
    int target = 0;
    v1::GenerateRequest request;
    absl::Duration deadline;
    RequestRecord* record = nullptr;
    DoneCallback done;
  };

  void Work();

  const std::vector<std::string> targets_;
  const HttpFraming framing_;
  absl::Mutex mu_;
  std::deque<Attempt> queue_ ABSL_GUARDED_BY(mu_);
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<std::thread> workers_;
};

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_HTTP_TRANSPORT_H_
