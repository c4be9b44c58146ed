// The process group of a data-parallel mugl-train: the torchrun environment
// (MASTER_ADDR, MASTER_PORT, WORLD_SIZE, RANK, LOCAL_RANK,
// TORCHELASTIC_USE_AGENT_STORE) read and checked, the rendezvous (a c10d
// TCPStore that rank 0 hosts, or torchrun's agent hosts) and a
// ProcessGroupGloo over it, and the few collectives the trainer needs, each
// returning absl::Status with gloo's and c10d's messages turned into clear
// ones ("rank 1 did not arrive within 60 s", "lost the connection to a
// peer during the gradient all-reduce: ...").
//
// Who may call it: mugl-train, the trainer and tests. Collectives must be
// called by every rank in the same order; a ProcessGroup is not
// synchronised (one thread issues its collectives). No c10d types in this
// header; LibTorch's c10::Error never leaves it.
#ifndef MUGL_TRAIN_DISTRIBUTED_H_
#define MUGL_TRAIN_DISTRIBUTED_H_

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace mugl {

// What torchrun (or a Kubernetes Indexed Job, or a person) put in the
// environment. world_size 1 (WORLD_SIZE absent or 1): no process group.
struct DistributedEnv {
  int world_size = 1;
  int rank = 0;
  int local_rank = 0;
  std::string master_addr;  // host or address of the rendezvous store
  int master_port = 0;
  bool agent_store = false;  // TORCHELASTIC_USE_AGENT_STORE=True: the store
                             // is torchrun's, every rank is a client
  std::string store_prefix = "mugl";  // + "/" TORCHELASTIC_RESTART_COUNT
  bool distributed() const { return world_size > 1; }
};

// Reads the variables through `getenv` (tests pass their own). Errors name
// the variable: "WORLD_SIZE=abc is not a number", "RANK=2 is not below
// WORLD_SIZE=2", "MASTER_ADDR is not set (needed with WORLD_SIZE=2)".
absl::StatusOr<DistributedEnv> ReadDistributedEnv(
    const std::function<const char*(const char*)>& getenv);
absl::StatusOr<DistributedEnv> ReadDistributedEnv();  // the process's own

struct DistributedTimeouts {
  // Connecting: reaching the store, every rank arriving.
  double connect_seconds = 120;
  // One collective, and gloo's pairs connecting (a peer that hangs, not one
  // that dies: a dead peer's closed connection is noticed at once).
  double collective_seconds = 300;
};

class ProcessGroup {
 public:
  // Connects rank env.rank of env.world_size (world_size >= 2). Blocks
  // until every rank arrived or the connect timeout passed.
  static absl::StatusOr<std::unique_ptr<ProcessGroup>> Connect(
      const DistributedEnv& env, const DistributedTimeouts& timeouts);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const;
  int world_size() const;
  // The store's port (rank 0 hosting with MASTER_PORT=0: the one it got).
  int store_port() const;

  // In place, every rank's `tensor` (contiguous, float or double, same
  // shape everywhere) becomes the sum over ranks. `what` names the
  // collective in errors ("the gradient all-reduce").
  absl::Status AllReduceSum(torch::Tensor& tensor, const std::string& what);
  // Every rank's `tensor` becomes rank `root`'s.
  absl::Status Broadcast(torch::Tensor& tensor, int root,
                         const std::string& what);
  absl::Status Barrier(const std::string& what);
  // Every rank's string, by rank.
  absl::StatusOr<std::vector<std::string>> AllGatherString(
      const std::string& value, const std::string& what);

 private:
  struct Impl;
  explicit ProcessGroup(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Makes one status of every rank's: OK if all are OK, else the first
// failure on every rank: the failing rank's own status as it is, on the
// others naming its rank ("rank 0: cannot write ...").
// A failing collective is returned as it is.
absl::Status AgreeOnStatus(ProcessGroup& group, const absl::Status& mine,
                           const std::string& what);

}  // namespace mugl

#endif  // MUGL_TRAIN_DISTRIBUTED_H_
