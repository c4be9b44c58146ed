#include "train/distributed.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "model/torch_guard.h"

namespace mugl {
namespace {

std::chrono::milliseconds Millis(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0));
}

std::string Seconds(double seconds) { return absl::StrCat(seconds, " s"); }

// The message of an exception without LibTorch's backtrace and without
// gloo's "[/path/to/pair.cc:598] " prefix.
std::string CleanMessage(const std::exception& e) {
  std::string message;
  if (const auto* c10 = dynamic_cast<const c10::Error*>(&e)) {
    message = c10->what_without_backtrace();
  } else {
    message = e.what();
  }
  const size_t newline = message.find('\n');
  if (newline != std::string::npos) message.resize(newline);
  if (!message.empty() && message[0] == '[') {
    const size_t close = message.find("] ");
    if (close != std::string::npos) message = message.substr(close + 2);
  }
  return std::string(absl::StripAsciiWhitespace(message));
}

bool IsTimeout(const std::string& m) {
  return absl::StrContains(m, "Timed out") ||
         absl::StrContains(m, "timed out") || absl::StrContains(m, "Timeout") ||
         absl::StrContains(m, "timeout");
}

bool IsLostPeer(const std::string& m) {
  for (const char* s : {"Connection closed", "Connection reset", "Broken pipe",
                        "Read error", "Write error", "ECONNRESET", "EPIPE",
                        "Connection refused", "Socket closed"}) {
    if (absl::StrContains(m, s)) return true;
  }
  return false;
}

// A failed collective as a clear status.
absl::Status CollectiveError(const std::exception& e, const std::string& what,
                             double timeout_seconds) {
  const std::string m = CleanMessage(e);
  if (IsLostPeer(m)) {
    return absl::UnavailableError(
        absl::StrCat("lost the connection to a peer during ", what,
                     " (did a rank die?): ", m));
  }
  if (IsTimeout(m)) {
    return absl::DeadlineExceededError(absl::StrCat(
        "a peer did not reach ", what, " within ", Seconds(timeout_seconds),
        " (a rank hangs or is far "
        "slower; --dist-timeout): ",
        m));
  }
  return absl::InternalError(absl::StrCat(what, " failed: ", m));
}

absl::StatusOr<int> ParseInt(const char* name, const char* value, int low) {
  int parsed = 0;
  if (!absl::SimpleAtoi(value, &parsed)) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, "=", value, " is not a number"));
  }
  if (parsed < low) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, "=", value, " must be at least ", low));
  }
  return parsed;
}

bool IsLoopback(const std::string& host) {
  return host == "localhost" || absl::StartsWith(host, "127.") || host == "::1";
}

}  // namespace

absl::StatusOr<DistributedEnv> ReadDistributedEnv(
    const std::function<const char*(const char*)>& getenv) {
  DistributedEnv env;
  auto get = [&](const char* name) -> const char* {
    const char* v = getenv(name);
    return (v != nullptr && *v != '\0') ? v : nullptr;
  };
  if (const char* w = get("WORLD_SIZE")) {
    absl::StatusOr<int> parsed = ParseInt("WORLD_SIZE", w, 1);
    if (!parsed.ok()) return parsed.status();
    env.world_size = *parsed;
  }
  if (const char* r = get("RANK")) {
    absl::StatusOr<int> parsed = ParseInt("RANK", r, 0);
    if (!parsed.ok()) return parsed.status();
    env.rank = *parsed;
  } else if (env.world_size > 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "RANK is not set (needed with WORLD_SIZE=", env.world_size, ")"));
  }
  if (env.rank >= env.world_size) {
    return absl::InvalidArgumentError(absl::StrCat(
        "RANK=", env.rank, " is not below WORLD_SIZE=", env.world_size));
  }
  if (const char* l = get("LOCAL_RANK")) {
    absl::StatusOr<int> parsed = ParseInt("LOCAL_RANK", l, 0);
    if (!parsed.ok()) return parsed.status();
    env.local_rank = *parsed;
  }
  if (!env.distributed()) return env;
  const char* addr = get("MASTER_ADDR");
  if (addr == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        "MASTER_ADDR is not set (needed with WORLD_SIZE=", env.world_size,
        ")"));
  }
  env.master_addr = addr;
  const char* port = get("MASTER_PORT");
  if (port == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        "MASTER_PORT is not set (needed with WORLD_SIZE=", env.world_size,
        ")"));
  }
  absl::StatusOr<int> parsed = ParseInt("MASTER_PORT", port, 0);
  if (!parsed.ok()) return parsed.status();
  if (*parsed > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("MASTER_PORT=", port, " is not a port (0..65535)"));
  }
  env.master_port = *parsed;
  if (const char* agent = get("TORCHELASTIC_USE_AGENT_STORE")) {
    const std::string a = absl::AsciiStrToLower(agent);
    env.agent_store = a == "true" || a == "1";
  }
  if (const char* restart = get("TORCHELASTIC_RESTART_COUNT")) {
    env.store_prefix = absl::StrCat("mugl/", restart);  // PrefixStore adds "/"
  }
  return env;
}

absl::StatusOr<DistributedEnv> ReadDistributedEnv() {
  return ReadDistributedEnv([](const char* name) { return std::getenv(name); });
}

struct ProcessGroup::Impl {
  DistributedEnv env;
  DistributedTimeouts timeouts;
  c10::intrusive_ptr<c10d::TCPStore> tcp_store;
  c10::intrusive_ptr<c10d::Store> store;  // prefixed
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;

  // Runs one collective (`start` returns its Work) and waits for it.
  template <typename Start>
  absl::Status Run(const std::string& what, Start&& start) {
    try {
      c10::intrusive_ptr<c10d::Work> work = start();
      work->wait();
      return absl::OkStatus();
    } catch (const std::exception& e) {
      return CollectiveError(e, what, timeouts.collective_seconds);
    }
  }
};

ProcessGroup::ProcessGroup(std::unique_ptr<Impl> impl)
    : impl_(std::move(impl)) {}

ProcessGroup::~ProcessGroup() {
  try {
    impl_->gloo.reset();
    impl_->store.reset();
    impl_->tcp_store.reset();
  } catch (const std::exception&) {
  }
}

int ProcessGroup::rank() const { return impl_->env.rank; }
int ProcessGroup::world_size() const { return impl_->env.world_size; }
int ProcessGroup::store_port() const { return impl_->tcp_store->getPort(); }

absl::StatusOr<std::unique_ptr<ProcessGroup>> ProcessGroup::Connect(
    const DistributedEnv& env, const DistributedTimeouts& timeouts) {
  if (!env.distributed()) {
    return absl::InvalidArgumentError("a process group needs WORLD_SIZE >= 2");
  }
  auto impl = std::make_unique<Impl>();
  impl->env = env;
  impl->timeouts = timeouts;
  const std::string where = absl::StrCat(env.master_addr, ":", env.master_port);
  const bool server = env.rank == 0 && !env.agent_store;
  // 1. The store.
  try {
    c10d::TCPStoreOptions o;
    o.port = static_cast<uint16_t>(env.master_port);
    o.isServer = server;
    o.waitWorkers = false;
    o.timeout = Millis(timeouts.connect_seconds);
    impl->tcp_store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, o);
  } catch (const std::exception& e) {
    const std::string m = CleanMessage(e);
    if (server) {
      return absl::UnavailableError(absl::StrCat(
          "rank 0 cannot host the rendezvous store on ", where, ": ", m));
    }
    return absl::DeadlineExceededError(
        absl::StrCat("could not reach the rendezvous store at ", where,
                     " within ", Seconds(timeouts.connect_seconds), " (",
                     env.agent_store ? "torchrun's agent hosts it"
                                     : "rank 0 hosts it: did it start?",
                     "): ", m));
  }
  // 2. Every rank arrives, saying its world size.
  std::vector<std::string> keys;
  for (int r = 0; r < env.world_size; ++r) {
    keys.push_back(absl::StrCat("arrived/", r));
  }
  try {
    impl->store = c10::make_intrusive<c10d::PrefixStore>(env.store_prefix,
                                                         impl->tcp_store);
    const std::string mine = absl::StrCat(env.world_size);
    impl->store->set(keys[env.rank],
                     std::vector<uint8_t>(mine.begin(), mine.end()));
  } catch (const std::exception& e) {
    return absl::UnavailableError(
        absl::StrCat("the rendezvous store at ", where, ": ", CleanMessage(e)));
  }
  try {
    impl->store->wait(keys, Millis(timeouts.connect_seconds));
  } catch (const std::exception& e) {
    std::vector<std::string> missing;
    try {
      for (int r = 0; r < env.world_size; ++r) {
        if (!impl->store->check({keys[r]})) missing.push_back(absl::StrCat(r));
      }
    } catch (const std::exception&) {
    }
    if (missing.empty()) {
      return absl::DeadlineExceededError(absl::StrCat(
          "not every rank arrived within ", Seconds(timeouts.connect_seconds),
          ": ", CleanMessage(e)));
    }
    return absl::DeadlineExceededError(absl::StrCat(
        missing.size() == 1 ? "rank " : "ranks ", absl::StrJoin(missing, ", "),
        " did not arrive within ", Seconds(timeouts.connect_seconds),
        " (WORLD_SIZE=", env.world_size, "; --dist-connect-timeout)"));
  }
  try {
    std::vector<std::string> sizes;
    bool differ = false;
    for (int r = 0; r < env.world_size; ++r) {
      std::vector<uint8_t> v = impl->store->get(keys[r]);
      sizes.push_back(
          absl::StrCat("rank ", r, " has ", std::string(v.begin(), v.end())));
      differ |= std::string(v.begin(), v.end()) != absl::StrCat(env.world_size);
    }
    if (differ) {
      return absl::InvalidArgumentError(absl::StrCat(
          "ranks disagree on WORLD_SIZE: ", absl::StrJoin(sizes, ", ")));
    }
  } catch (const std::exception& e) {
    return absl::UnavailableError(
        absl::StrCat("the rendezvous store at ", where, ": ", CleanMessage(e)));
  }
  // 3. Gloo over it.
  try {
    // Gloo's context timeout bounds every collective (and the pairs'
    // connecting, quick now that every rank arrived).
    auto options = c10d::ProcessGroupGloo::Options::create(
        Millis(timeouts.collective_seconds));
    if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME");
        ifname != nullptr && *ifname != '\0') {
      options->devices.push_back(
          c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    } else if (IsLoopback(env.master_addr)) {
      options->devices.push_back(
          c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    } else {
      options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    }
    options->threads = 2;
    auto gloo_store =
        c10::make_intrusive<c10d::PrefixStore>("gloo", impl->store);
    impl->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(
        gloo_store, env.rank, env.world_size, options);
  } catch (const std::exception& e) {
    const std::string m = CleanMessage(e);
    if (IsLostPeer(m)) {
      return absl::UnavailableError(
          absl::StrCat("lost the connection to a peer while connecting: ", m));
    }
    return absl::DeadlineExceededError(
        absl::StrCat("the ranks could not connect to each other within ",
                     Seconds(timeouts.collective_seconds), ": ", m));
  }
  return std::unique_ptr<ProcessGroup>(new ProcessGroup(std::move(impl)));
}

absl::Status ProcessGroup::AllReduceSum(torch::Tensor& tensor,
                                        const std::string& what) {
  return impl_->Run(what, [&]() {
    std::vector<torch::Tensor> tensors = {tensor};
    c10d::AllreduceOptions o;
    o.reduceOp = c10d::ReduceOp::SUM;
    o.timeout = Millis(impl_->timeouts.collective_seconds);
    return impl_->gloo->allreduce(tensors, o);
  });
}

absl::Status ProcessGroup::Broadcast(torch::Tensor& tensor, int root,
                                     const std::string& what) {
  return impl_->Run(what, [&]() {
    std::vector<torch::Tensor> tensors = {tensor};
    c10d::BroadcastOptions o;
    o.rootRank = root;
    o.timeout = Millis(impl_->timeouts.collective_seconds);
    return impl_->gloo->broadcast(tensors, o);
  });
}

absl::Status ProcessGroup::Barrier(const std::string& what) {
  return impl_->Run(what, [&]() {
    c10d::BarrierOptions o;
    o.timeout = Millis(impl_->timeouts.collective_seconds);
    return impl_->gloo->barrier(o);
  });
}

absl::StatusOr<std::vector<std::string>> ProcessGroup::AllGatherString(
    const std::string& value, const std::string& what) {
  const int w = world_size();
  std::vector<torch::Tensor> lengths_out;
  torch::Tensor length;
  absl::Status status = RunTorchGuarded(what.c_str(), [&]() {
    length =
        torch::full({1}, static_cast<int64_t>(value.size()), torch::kInt64);
    for (int r = 0; r < w; ++r)
      lengths_out.push_back(torch::empty({1}, torch::kInt64));
    return absl::OkStatus();
  });
  if (!status.ok()) return status;
  // Every rank's `in` into `outs` (one tensor a rank, allocated).
  auto allgather = [&](const torch::Tensor& in,
                       std::vector<torch::Tensor>& outs) {
    return impl_->Run(what, [&]() {
      std::vector<std::vector<torch::Tensor>> out = {outs};
      std::vector<torch::Tensor> inputs = {in};
      c10d::AllgatherOptions o;
      o.timeout = Millis(impl_->timeouts.collective_seconds);
      auto work = impl_->gloo->allgather(out, inputs, o);
      work->wait();
      outs = out[0];
      return work;
    });
  };
  status = allgather(length, lengths_out);
  if (!status.ok()) return status;
  int64_t longest = 1;
  for (const torch::Tensor& l : lengths_out) {
    longest = std::max(longest, l.item<int64_t>());
  }
  torch::Tensor bytes = torch::zeros({longest}, torch::kUInt8);
  std::copy(value.begin(), value.end(),
            reinterpret_cast<char*>(bytes.data_ptr<uint8_t>()));
  std::vector<torch::Tensor> gathered;
  for (int r = 0; r < w; ++r)
    gathered.push_back(torch::empty({longest}, torch::kUInt8));
  status = allgather(bytes, gathered);
  if (!status.ok()) return status;
  std::vector<std::string> result;
  for (int r = 0; r < w; ++r) {
    const char* data =
        reinterpret_cast<const char*>(gathered[r].data_ptr<uint8_t>());
    result.emplace_back(data,
                        static_cast<size_t>(lengths_out[r].item<int64_t>()));
  }
  return result;
}

absl::Status AgreeOnStatus(ProcessGroup& group, const absl::Status& mine,
                           const std::string& what) {
  // "" for OK, else the code and the message.
  const std::string encoded =
      mine.ok()
          ? ""
          : absl::StrCat(static_cast<int>(mine.code()), ":", mine.message());
  absl::StatusOr<std::vector<std::string>> all =
      group.AllGatherString(encoded, what);
  if (!all.ok()) return all.status();
  for (size_t r = 0; r < all->size(); ++r) {
    const std::string& e = (*all)[r];
    if (e.empty()) continue;
    if (static_cast<int>(r) == group.rank()) return mine;
    const size_t colon = e.find(':');
    int code = static_cast<int>(absl::StatusCode::kInternal);
    (void)absl::SimpleAtoi(e.substr(0, colon), &code);
    return absl::Status(static_cast<absl::StatusCode>(code),
                        absl::StrCat("rank ", r, ": ", e.substr(colon + 1)));
  }
  return absl::OkStatus();
}

}  // namespace mugl
