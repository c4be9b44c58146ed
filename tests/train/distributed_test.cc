// The pieces of data-parallel training, in one process: torchrun's
// environment read and refused with clear errors; the rank agreement's
// messages; the loss's shares over global denominators summing to the
// whole batch's loss; the synchronised BatchNorm equal to torch's on one
// rank; and a real two-rank ProcessGroup on 127.0.0.1 (two threads): its
// collectives, a rank that never arrives, a peer that leaves.
#include "train/distributed.h"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <thread>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "train/loss.h"
#include "train/rank_agreement.h"
#include "train/sync_batch_norm.h"

namespace mugl {
namespace {

using Env = std::map<std::string, std::string>;

absl::StatusOr<DistributedEnv> Read(const Env& env) {
  return ReadDistributedEnv([&](const char* name) -> const char* {
    auto it = env.find(name);
    return it == env.end() ? nullptr : it->second.c_str();
  });
}

std::string ErrorOf(const Env& env) {
  absl::StatusOr<DistributedEnv> e = Read(env);
  return e.ok() ? "ok" : std::string(e.status().message());
}

TEST(DistributedEnvTest, ReadsTorchrunsVariablesAndNamesTheBadOne) {
  absl::StatusOr<DistributedEnv> single = Read({});
  ASSERT_TRUE(single.ok());
  EXPECT_FALSE(single->distributed());
  EXPECT_FALSE(Read({{"WORLD_SIZE", "1"}})->distributed());

  Env good = {{"WORLD_SIZE", "2"},
              {"RANK", "1"},
              {"LOCAL_RANK", "1"},
              {"MASTER_ADDR", "127.0.0.1"},
              {"MASTER_PORT", "29500"},
              {"TORCHELASTIC_USE_AGENT_STORE", "True"},
              {"TORCHELASTIC_RESTART_COUNT", "3"}};
  absl::StatusOr<DistributedEnv> e = Read(good);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_TRUE(e->distributed());
  EXPECT_EQ(e->world_size, 2);
  EXPECT_EQ(e->rank, 1);
  EXPECT_EQ(e->local_rank, 1);
  EXPECT_EQ(e->master_port, 29500);
  EXPECT_TRUE(e->agent_store);
  EXPECT_EQ(e->store_prefix, "mugl/3");

  EXPECT_EQ(ErrorOf({{"WORLD_SIZE", "abc"}}), "WORLD_SIZE=abc is not a number");
  EXPECT_EQ(ErrorOf({{"WORLD_SIZE", "0"}}), "WORLD_SIZE=0 must be at least 1");
  Env bad = good;
  bad["RANK"] = "2";
  EXPECT_EQ(ErrorOf(bad), "RANK=2 is not below WORLD_SIZE=2");
  bad = good;
  bad.erase("RANK");
  EXPECT_EQ(ErrorOf(bad), "RANK is not set (needed with WORLD_SIZE=2)");
  bad = good;
  bad.erase("MASTER_ADDR");
  EXPECT_EQ(ErrorOf(bad), "MASTER_ADDR is not set (needed with WORLD_SIZE=2)");
  bad = good;
  bad["MASTER_PORT"] = "70000";
  EXPECT_EQ(ErrorOf(bad), "MASTER_PORT=70000 is not a port (0..65535)");
  bad = good;
  bad["LOCAL_RANK"] = "x";
  EXPECT_EQ(ErrorOf(bad), "LOCAL_RANK=x is not a number");
}

TEST(RankAgreementTest, NamesWhatDisagreesAndEachRanksValue) {
  EXPECT_TRUE(CompareRankFacts({{{"--lr", "0.01"}}, {{"--lr", "0.01"}}}).ok());
  absl::Status s = CompareRankFacts({{{"--lr", "0.015"}, {"--seed", "1"}},
                                     {{"--lr", "0.01"}, {"--seed", "1"}}});
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "ranks disagree on --lr: rank 0 has 0.015, rank 1 has 0.01");
  s = CompareRankFacts({{{"a", "1"}}, {{"a", "1"}, {"b", "2"}}, {{"a", "3"}}});
  EXPECT_EQ(s.message(),
            "ranks disagree on a: rank 0 has 1, rank 1 has 1, rank 2 has 3; "
            "ranks disagree on b: rank 0 has (none), rank 1 has 2, rank 2 has "
            "(none)");
}

// A batch of random targets and predictions, B samples.
struct Batch {
  LossTargets t;
  torch::Tensor rot6d, root, seq, kl;
};

Batch RandomBatch(int64_t b) {
  torch::manual_seed(7);
  Batch x;
  x.t.rot6d = torch::randn({b, 64, 288});
  x.t.mask = (torch::rand({b, 64, 144}) > 0.3).to(torch::kFloat32);
  x.t.labels =
      torch::tensor(std::vector<int64_t>{0, 56, 3, 98, 57, 1}, torch::kInt64)
          .slice(0, 0, b);
  x.t.root = torch::randn({b, 64, 6});
  x.t.seq = torch::rand({b, 64, 1});
  x.t.mean_pose = torch::randn({b, 144}) * 0.1;
  x.t.positions = PositionsFromRot6d(x.t.rot6d, x.t.mean_pose);
  x.rot6d = x.t.rot6d + 0.1 * torch::randn({b, 64, 288});
  x.root = torch::randn({b, 64, 6});
  x.seq = torch::rand({b, 64, 1});
  x.kl = torch::rand({b});  // per-sample values; the term is their mean
  return x;
}

LossTargets Rows(const LossTargets& t, int64_t lo, int64_t hi) {
  LossTargets s;
  s.rot6d = t.rot6d.slice(0, lo, hi);
  s.mask = t.mask.slice(0, lo, hi);
  s.labels = t.labels.slice(0, lo, hi);
  s.root = t.root.slice(0, lo, hi);
  s.seq = t.seq.slice(0, lo, hi);
  s.mean_pose = t.mean_pose.slice(0, lo, hi);
  s.positions = t.positions.slice(0, lo, hi);
  return s;
}

TEST(LossSharesTest, TheRanksSharesSumToTheWholeBatchsLoss) {
  Batch x = RandomBatch(6);
  LossWeights w;
  const double kl_weight = 0.07;
  LossTerms whole =
      MuglLoss(x.rot6d, x.root, x.seq, x.kl.mean(), x.t, w, kl_weight);
  // Shards of 2 and 4 samples: unequal on purpose.
  const int64_t cut = 2;
  LossDenominators a = LocalLossDenominators(Rows(x.t, 0, cut));
  LossDenominators b = LocalLossDenominators(Rows(x.t, cut, 6));
  LossDenominators g;
  g.mask_person1 = a.mask_person1 + b.mask_person1;
  g.mask_person2 = a.mask_person2 + b.mask_person2;
  g.mask_root = a.mask_root + b.mask_root;
  g.samples = a.samples + b.samples;
  EXPECT_EQ(g.samples, 6);
  LossTerms sum;
  bool first = true;
  for (auto [lo, hi] : {std::pair<int64_t, int64_t>{0, cut}, {cut, 6}}) {
    LossTerms s = MuglLoss(x.rot6d.slice(0, lo, hi), x.root.slice(0, lo, hi),
                           x.seq.slice(0, lo, hi), x.kl.slice(0, lo, hi).mean(),
                           Rows(x.t, lo, hi), w, kl_weight, &g);
    if (first) {
      sum = s;
      first = false;
      continue;
    }
    sum.total = sum.total + s.total;
    sum.l3d = sum.l3d + s.l3d;
    sum.l6d = sum.l6d + s.l6d;
    sum.leg = sum.leg + s.leg;
    sum.kl = sum.kl + s.kl;
    sum.root = sum.root + s.root;
    sum.seq = sum.seq + s.seq;
  }
  auto near = [](const torch::Tensor& p, const torch::Tensor& q) {
    const double a = p.item<double>(), b = q.item<double>();
    return std::abs(a - b) <= 1e-5 * std::max(1.0, std::abs(b));
  };
  EXPECT_TRUE(near(sum.total, whole.total))
      << sum.total.item<double>() << " vs " << whole.total.item<double>();
  EXPECT_TRUE(near(sum.l3d, whole.l3d));
  EXPECT_TRUE(near(sum.l6d, whole.l6d));
  EXPECT_TRUE(near(sum.leg, whole.leg));
  EXPECT_GT(whole.leg.item<double>(), 0);
  EXPECT_TRUE(near(sum.kl, whole.kl));
  EXPECT_TRUE(near(sum.root, whole.root));
  EXPECT_TRUE(near(sum.seq, whole.seq));
}

// One rank: the all-reduce is the identity.
class OneRank : public BatchNormSync {
 public:
  void AllReduceSum(torch::Tensor&) override { ++calls; }
  int calls = 0;
};

TEST(SyncBatchNormTest, OnOneRankItIsTorchsBatchNorm) {
  torch::manual_seed(3);
  torch::nn::BatchNorm2d a(3), b(3);
  {
    torch::NoGradGuard no_grad;
    for (auto* bn : {&a, &b}) {
      (*bn)->weight.copy_(torch::tensor({1.5f, -0.5f, 2.0f}));
      (*bn)->bias.copy_(torch::tensor({0.1f, 0.2f, -0.3f}));
    }
  }
  torch::Tensor x = (torch::randn({5, 3, 4, 2}) * 3 + 2).requires_grad_(true);
  torch::Tensor x2 = x.detach().clone().requires_grad_(true);
  OneRank sync;
  torch::Tensor want = a(x);
  torch::Tensor got = SyncBatchNorm2d(*b, x2, sync);
  EXPECT_TRUE(torch::allclose(got, want, 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(b->running_mean, a->running_mean, 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(b->running_var, a->running_var, 1e-6, 1e-6));
  torch::Tensor w = torch::randn({5, 3, 4, 2});
  (want * w).sum().backward();
  (got * w).sum().backward();
  EXPECT_EQ(sync.calls, 2);  // forward and backward
  EXPECT_TRUE(torch::allclose(x2.grad(), x.grad(), 1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(b->weight.grad(), a->weight.grad(), 1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(b->bias.grad(), a->bias.grad(), 1e-4, 1e-5));
}

int FreePort() {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

DistributedEnv Loopback(int rank, int world, int port) {
  DistributedEnv e;
  e.world_size = world;
  e.rank = rank;
  e.master_addr = "127.0.0.1";
  e.master_port = port;
  return e;
}

double SecondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t)
      .count();
}

TEST(ProcessGroupTest, TwoRanksOnLoopbackReduceBroadcastAndGather) {
  const int port = FreePort();
  DistributedTimeouts timeouts;
  timeouts.connect_seconds = 20;
  timeouts.collective_seconds = 20;
  std::string errors[2];
  std::vector<std::string> gathered[2];
  float sums[2] = {0, 0}, broadcast[2] = {0, 0};
  auto rank = [&](int r) {
    auto g = ProcessGroup::Connect(Loopback(r, 2, port), timeouts);
    if (!g.ok()) {
      errors[r] = std::string(g.status().message());
      return;
    }
    torch::Tensor t = torch::full({3}, static_cast<float>(r + 1));
    absl::Status s = (*g)->AllReduceSum(t, "a test all-reduce");
    sums[r] = t[2].item<float>();
    torch::Tensor b = torch::full({2}, static_cast<float>(10 * (r + 1)));
    if (s.ok()) s = (*g)->Broadcast(b, 1, "a test broadcast");
    broadcast[r] = b[0].item<float>();
    if (s.ok()) s = (*g)->Barrier("a test barrier");
    if (s.ok()) {
      auto all = (*g)->AllGatherString(r == 0 ? "zero" : "the first", "x");
      if (all.ok()) gathered[r] = *all;
      s = all.status();
    }
    if (s.ok()) {
      s = AgreeOnStatus(
          **g, r == 1 ? absl::NotFoundError("no data") : absl::OkStatus(),
          "a test agreement");
    }
    errors[r] = s.ok() ? "" : std::string(s.message());
  };
  std::thread t0(rank, 0), t1(rank, 1);
  t0.join();
  t1.join();
  for (int r = 0; r < 2; ++r) {
    // The failing rank keeps its own message (mugl-train prefixes its
    // rank); the others are told whose it is.
    EXPECT_EQ(errors[r], r == 1 ? "no data" : "rank 1: no data") << r;
    EXPECT_EQ(sums[r], 3.0f);
    EXPECT_EQ(broadcast[r], 20.0f);
    EXPECT_EQ(gathered[r], (std::vector<std::string>{"zero", "the first"}));
  }
}

// As under torchrun (TORCHELASTIC_USE_AGENT_STORE=True): the store is
// someone else's (the agent's), every rank is a client of it.
TEST(ProcessGroupTest, UnderTorchrunsAgentStoreEveryRankIsAClient) {
  const int port = FreePort();
  c10d::TCPStoreOptions o;
  o.port = static_cast<uint16_t>(port);
  o.isServer = true;
  o.waitWorkers = false;
  auto agent = c10::make_intrusive<c10d::TCPStore>("127.0.0.1", o);
  DistributedTimeouts timeouts;
  timeouts.connect_seconds = 20;
  timeouts.collective_seconds = 20;
  double sums[2] = {0, 0};
  std::string errors[2];
  auto rank = [&](int r) {
    DistributedEnv e = Loopback(r, 2, port);
    e.agent_store = true;
    e.store_prefix = "mugl/1";  // TORCHELASTIC_RESTART_COUNT=1
    auto g = ProcessGroup::Connect(e, timeouts);
    if (!g.ok()) {
      errors[r] = std::string(g.status().message());
      return;
    }
    torch::Tensor t = torch::full({1}, 1.5 * (r + 1), torch::kFloat64);
    absl::Status s = (*g)->AllReduceSum(t, "a test all-reduce");
    errors[r] = s.ok() ? "" : std::string(s.message());
    sums[r] = t.item<double>();
  };
  std::thread t0(rank, 0), t1(rank, 1);
  t0.join();
  t1.join();
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(errors[r], "") << r;
    EXPECT_EQ(sums[r], 4.5) << r;
  }
  EXPECT_TRUE(agent->check({"mugl/1/arrived/0", "mugl/1/arrived/1"}));
}

TEST(ProcessGroupTest, ARankThatNeverArrivesIsNamedWithinTheTimeout) {
  DistributedTimeouts timeouts;
  timeouts.connect_seconds = 2;
  const auto start = std::chrono::steady_clock::now();
  auto g = ProcessGroup::Connect(Loopback(0, 3, FreePort()), timeouts);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().message(),
            "ranks 1, 2 did not arrive within 2 s (WORLD_SIZE=3; "
            "--dist-connect-timeout)");
  EXPECT_LT(SecondsSince(start), 15);
  // A rank whose rendezvous store (rank 0) is not there.
  auto client = ProcessGroup::Connect(Loopback(1, 2, FreePort()), timeouts);
  ASSERT_FALSE(client.ok());
  EXPECT_NE(client.status().message().find(
                "could not reach the rendezvous store at 127.0.0.1:"),
            std::string::npos)
      << client.status();
  EXPECT_LT(SecondsSince(start), 30);
}

TEST(ProcessGroupTest, APeerThatLeavesIsALostConnectionNotAHang) {
  const int port = FreePort();
  DistributedTimeouts timeouts;
  timeouts.connect_seconds = 20;
  timeouts.collective_seconds = 20;
  std::string error;
  double waited = 0;
  std::thread survivor([&]() {
    auto g = ProcessGroup::Connect(Loopback(0, 2, port), timeouts);
    if (!g.ok()) {
      error = std::string(g.status().message());
      return;
    }
    torch::Tensor t = torch::ones({4});
    absl::Status s = (*g)->AllReduceSum(t, "the first all-reduce");
    const auto start = std::chrono::steady_clock::now();
    if (s.ok()) s = (*g)->AllReduceSum(t, "the gradient all-reduce");
    waited = SecondsSince(start);
    error = s.ok() ? "" : std::string(s.message());
  });
  std::thread leaver([&]() {
    auto g = ProcessGroup::Connect(Loopback(1, 2, port), timeouts);
    if (!g.ok()) return;
    torch::Tensor t = torch::ones({4});
    (void)(*g)->AllReduceSum(t, "the first all-reduce");
    g->reset();  // closes its connections, as a dying process would
  });
  leaver.join();
  survivor.join();
  EXPECT_NE(error.find("during the gradient all-reduce"), std::string::npos)
      << error;
  EXPECT_LT(waited, 15) << error;
}

}  // namespace
}  // namespace mugl
