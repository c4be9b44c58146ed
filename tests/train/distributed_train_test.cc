// Data-parallel mugl-train end to end: the built tool run as two processes
// on 127.0.0.1 with torchrun's variables (WORLD_SIZE, RANK, MASTER_ADDR,
// MASTER_PORT): two ranks with a global batch of 8 (4 each) end where one
// process with 8 does, BatchNorm running statistics included; only rank 0
// writes; ranks that disagree, a rank that never arrives, a rank killed
// mid-run, a rank that hangs, a data file replaced mid-run and a stop asked
// on rank 1 all end every rank cleanly, bounded in time; a stopped two-rank
// run resumes in one process.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "model/state_dict.h"
#include "tests/train/tiny_training_data.h"
#include "train/dataset_distill.h"

extern char** environ;

namespace mugl {
namespace {

using Clock = std::chrono::steady_clock;

std::string Dir(const std::string& name) {
  return ::testing::TempDir() + "/distributed_train_test_" +
         std::to_string(getpid()) + "_" + name;
}

std::string MakeData(const std::string& name, uint64_t seed) {
  const std::string path = Dir(name);
  WriteTinyTrainingData(path, seed);
  return path;
}

// 24 samples of 3 classes: 3 steps of 8 per epoch.
const std::string& DataFile() {
  static const std::string* path = new std::string(MakeData("data.h5", 5));
  return *path;
}

int FreePort() {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

// The learning rate of the runs compared (MUGL_TEST_LR overrides it, to
// measure).
const char* const kLr =
    getenv("MUGL_TEST_LR") != nullptr ? getenv("MUGL_TEST_LR") : "0.003";

std::string Tool() {
  return std::string(MUGL_BINARY_DIR) + "/tools/mugl-train";
}

// A running mugl-train; its stdout and stderr go to `log`.
struct Process {
  pid_t pid = -1;
  std::string log;
};

Process Spawn(const std::vector<std::string>& args,
              const std::vector<std::string>& env, const std::string& log) {
  std::vector<std::string> all_env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv = *e;
    bool replaced = false;
    for (const std::string& mine : env) {
      replaced |= kv.substr(0, kv.find('=')) == mine.substr(0, mine.find('='));
    }
    if (!replaced) all_env.push_back(kv);
  }
  all_env.insert(all_env.end(), env.begin(), env.end());
  Process p;
  p.log = log;
  p.pid = fork();
  if (p.pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv, envp;
    std::string tool = Tool();
    argv.push_back(tool.data());
    for (const std::string& a : args)
      argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    for (std::string& e : all_env) envp.push_back(e.data());
    envp.push_back(nullptr);
    execve(tool.c_str(), argv.data(), envp.data());
    _exit(127);
  }
  return p;
}

// The exit code, or -1 if it did not end within `seconds` (then killed) or
// died of a signal.
int Wait(Process& p, double seconds) {
  const Clock::time_point end =
      Clock::now() + std::chrono::milliseconds(static_cast<int>(seconds * 1e3));
  while (Clock::now() < end) {
    int status = 0;
    if (waitpid(p.pid, &status, WNOHANG) == p.pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(p.pid, SIGKILL);
  waitpid(p.pid, nullptr, 0);
  return -1;
}

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool Exists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0;
}

using Flags = std::vector<std::pair<std::string, std::string>>;

// A tiny run's flags, `changes` replacing or adding some.
std::vector<std::string> Common(const std::string& data, const std::string& out,
                                const Flags& changes = {}) {
  Flags flags = {{"--data", data},      {"--out-dir", out},   {"--epochs", "2"},
                 {"--batch-size", "8"}, {"--threads", "1"},   {"--seed", "17"},
                 {"--lr", kLr},         {"--save-every", "0"}};
  for (const auto& [flag, value] : changes) {
    bool found = false;
    for (auto& [f, v] : flags) {
      if (f == flag) {
        v = value;
        found = true;
      }
    }
    if (!found) flags.emplace_back(flag, value);
  }
  std::vector<std::string> args;
  for (const auto& [f, v] : flags) {
    args.push_back(f);
    args.push_back(v);
  }
  return args;
}

std::vector<std::string> RankEnv(int rank, int world, int port) {
  return {"WORLD_SIZE=" + std::to_string(world), "RANK=" + std::to_string(rank),
          "LOCAL_RANK=" + std::to_string(rank), "MASTER_ADDR=127.0.0.1",
          "MASTER_PORT=" + std::to_string(port)};
}

// Two ranks with `args0` and `args1`; both exit codes after at most
// `seconds`.
std::pair<int, int> RunTwo(const std::vector<std::string>& args0,
                           const std::vector<std::string>& args1,
                           const std::string& name, double seconds,
                           Process* p0 = nullptr, Process* p1 = nullptr) {
  const int port = FreePort();
  Process a = Spawn(args0, RankEnv(0, 2, port), Dir(name + "-rank0.log"));
  Process b = Spawn(args1, RankEnv(1, 2, port), Dir(name + "-rank1.log"));
  const int ca = Wait(a, seconds), cb = Wait(b, seconds);
  if (p0 != nullptr) *p0 = a;
  if (p1 != nullptr) *p1 = b;
  return {ca, cb};
}

// The largest absolute difference between two state dicts' floating-point
// tensors whose names contain `part` (all: ""), and where it is.
std::pair<double, std::string> Largest(const StateDict& a, const StateDict& b,
                                       const std::string& part) {
  std::pair<double, std::string> worst = {0.0, ""};
  EXPECT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first);
    const torch::Tensor& x = a[i].second;
    const torch::Tensor& y = b[i].second;
    if (a[i].first.find(part) == std::string::npos) continue;
    if (!x.is_floating_point()) {
      EXPECT_TRUE(torch::equal(x, y)) << a[i].first;
      continue;
    }
    const double diff = (x - y).abs().max().item<double>();
    if (getenv("MUGL_DEBUG_DIFF") != nullptr) {
      std::cout << a[i].first << " diff " << diff << " scale "
                << x.abs().max().item<double>() << "\n";
    }
    if (diff > worst.first) worst = {diff, a[i].first};
  }
  return worst;
}

// One process and two ranks (rank 1 with its own --out-dir, which it must
// not create) on the same flags; the two runs' out-dirs.
std::pair<std::string, std::string> OneAndTwo(const std::string& name,
                                              const Flags& changes) {
  const std::string one = Dir(name + "-one"), two = Dir(name + "-two"),
                    other = Dir(name + "-other");
  Process single =
      Spawn(Common(DataFile(), one, changes), {}, Dir(name + "-one.log"));
  EXPECT_EQ(Wait(single, 120), 0) << Read(single.log);
  Process p0, p1;
  auto [c0, c1] =
      RunTwo(Common(DataFile(), two, changes),
             Common(DataFile(), other, changes), name, 120, &p0, &p1);
  EXPECT_EQ(c0, 0) << Read(p0.log);
  EXPECT_EQ(c1, 0) << Read(p1.log);
  EXPECT_FALSE(Exists(other)) << "rank 1 wrote " << other;
  EXPECT_EQ(Read(p1.log), "");  // other ranks print only errors
  EXPECT_NE(Read(p0.log).find("2 ranks"), std::string::npos) << Read(p0.log);
  return {one, two};
}

// After one step the ranks' forward (BatchNorm running statistics) and
// gradients (Adam's first moment, 0.1 g, in the .state sidecar) equal one
// process's up to float summation order.
TEST(DistributedTrainTest, TwoRanksFirstStepIsOneProcesssFirstStep) {
  auto [one, two] = OneAndTwo("step1", {{"--max-steps", "1"}});
  const std::string name = "/stopped-e0000-s000001.mugl";
  Checkpoint a = *ReadCheckpoint(one + name);
  Checkpoint b = *ReadCheckpoint(two + name);
  EXPECT_EQ(b.manifest.provenance.details["world_size"], 2);
  EXPECT_EQ(a.manifest.provenance.details["world_size"], 1);
  auto [stats, stats_name] = Largest(a.weights, b.weights, ".running_");
  std::cout << "after 1 step, largest BatchNorm running-statistics "
               "difference: "
            << stats << " (" << stats_name << ")\n";
  EXPECT_LT(stats, 1e-5) << stats_name;
  Checkpoint sa = *ReadCheckpoint(one + name + ".state");
  Checkpoint sb = *ReadCheckpoint(two + name + ".state");
  auto [grad, grad_name] = Largest(sa.weights, sb.weights, ".exp_avg");
  double largest_moment = 0;
  for (const auto& [n, t] : sa.weights) {
    if (n.find(".exp_avg") != std::string::npos && t.is_floating_point()) {
      largest_moment = std::max(largest_moment, t.abs().max().item<double>());
    }
  }
  std::cout << "after 1 step, largest Adam-moment difference: " << grad << " ("
            << grad_name << "; largest moment " << largest_moment << ")\n";
  EXPECT_LT(grad, 1e-4 * largest_moment) << grad_name;
}

// Six steps (two epochs): Adam's step is about lr * sign(g) where g is
// near zero, so a last-bit difference of such a gradient can move a
// parameter by up to 2 lr a step; with lr 1e-4 the parameters stay within
// 2 * lr * 6 = 1.2e-3 (measured: about 5e-4), BatchNorm statistics too.
TEST(DistributedTrainTest, TwoRanksWithHalfTheBatchEndWhereOneProcessDoes) {
  auto [one, two] = OneAndTwo("steps6", {{"--lr", "0.0001"}});
  Checkpoint a = *ReadCheckpoint(one + "/final.mugl");
  Checkpoint b = *ReadCheckpoint(two + "/final.mugl");
  EXPECT_EQ(a.manifest.model_version, b.manifest.model_version);
  auto [worst, worst_name] = Largest(a.weights, b.weights, "");
  std::cout << "after 6 steps, largest difference, 2 ranks vs 1: " << worst
            << " (" << worst_name << ")\n";
  EXPECT_LT(worst, 1.2e-3) << worst_name;
  // The log: the group's global losses, as one process's.
  std::istringstream la(Read(one + "/train.jsonl")),
      lb(Read(two + "/train.jsonl"));
  std::string x, y;
  int lines = 0;
  while (std::getline(la, x) && std::getline(lb, y)) {
    const double lx = nlohmann::json::parse(x)["loss"].get<double>();
    const double ly = nlohmann::json::parse(y)["loss"].get<double>();
    EXPECT_NEAR(lx, ly, 1e-4 * lx);
    ++lines;
  }
  EXPECT_EQ(lines, 2);
}

// --precise-bn-batches with the prior's latents (--epochs 0: no step): the
// ranks' synchronised BatchNorm gives one process's statistics, the global
// batch's noise and components are one process's.
TEST(DistributedTrainTest, TwoRanksEstimateOneProcesssBatchNormStatistics) {
  auto [one, two] = OneAndTwo("precise_bn", {{"--epochs", "0"},
                                             {"--precise-bn-batches", "3"},
                                             {"--precise-bn-source", "prior"}});
  Checkpoint a = *ReadCheckpoint(one + "/final.mugl");
  Checkpoint b = *ReadCheckpoint(two + "/final.mugl");
  auto [stats, stats_name] = Largest(a.weights, b.weights, ".running_");
  std::cout << "precise BatchNorm statistics, largest difference 2 ranks vs "
               "1: "
            << stats << " (" << stats_name << ")\n";
  EXPECT_LT(stats, 1e-5) << stats_name;
  for (size_t i = 0; i < a.weights.size(); ++i) {
    if (a.weights[i].first.find("num_batches_tracked") != std::string::npos) {
      EXPECT_EQ(a.weights[i].second.item<int64_t>(), 3);
    }
  }
}

TEST(DistributedTrainTest, RanksThatDisagreeAllStopAndNameTheDifference) {
  const std::string out = Dir("disagree");
  Process p0, p1;
  auto [c0, c1] =
      RunTwo(Common(DataFile(), out),
             Common(DataFile(), out, {{"--lr", "0.01"}}), "lr", 60, &p0, &p1);
  EXPECT_EQ(c0, 1);
  EXPECT_EQ(c1, 1);
  const std::string want =
      "ranks disagree on --lr: rank 0 has 0.003, rank 1 has 0.01";
  EXPECT_NE(Read(p0.log).find(want), std::string::npos) << Read(p0.log);
  EXPECT_NE(Read(p1.log).find(want), std::string::npos) << Read(p1.log);
  EXPECT_FALSE(Exists(out + "/train.jsonl"));

  const std::string other_data = MakeData("other.h5", 6);
  auto [d0, d1] = RunTwo(Common(DataFile(), out), Common(other_data, out),
                         "data", 60, &p0, &p1);
  EXPECT_EQ(d0, 1);
  EXPECT_EQ(d1, 1);
  EXPECT_NE(Read(p0.log).find("ranks disagree on the data file (SHA-256"),
            std::string::npos)
      << Read(p0.log);
  EXPECT_FALSE(Exists(out + "/final.mugl"));
  EXPECT_FALSE(Exists(out + "/train.jsonl"));
}

TEST(DistributedTrainTest, ARankThatNeverArrivesEndsTheOtherWithinTheTimeout) {
  Process alone =
      Spawn(Common(DataFile(), Dir("alone"), {{"--dist-connect-timeout", "3"}}),
            RankEnv(0, 2, FreePort()), Dir("alone.log"));
  const Clock::time_point start = Clock::now();
  EXPECT_EQ(Wait(alone, 30), 1);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 25);
  EXPECT_NE(Read(alone.log).find("rank 1 did not arrive within 3 s"),
            std::string::npos)
      << Read(alone.log);
}

// Waits (bounded) until `path` holds at least one line.
bool WaitForLine(const std::string& path, double seconds) {
  const Clock::time_point end =
      Clock::now() + std::chrono::milliseconds(static_cast<int>(seconds * 1e3));
  while (Clock::now() < end) {
    if (Read(path).find('\n') != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

std::vector<std::string> Long(const std::string& out) {
  return Common(DataFile(), out,
                {{"--epochs", "400"}, {"--dist-timeout", "20"}});
}

TEST(DistributedTrainTest, ARankKilledMidRunEndsTheOtherWithAnError) {
  const std::string out = Dir("killed");
  const int port = FreePort();
  Process a = Spawn(Long(out), RankEnv(0, 2, port), Dir("killed-rank0.log"));
  Process b = Spawn(Long(out), RankEnv(1, 2, port), Dir("killed-rank1.log"));
  ASSERT_TRUE(WaitForLine(out + "/train.jsonl", 60)) << Read(a.log);
  kill(b.pid, SIGKILL);
  const Clock::time_point start = Clock::now();
  const int code = Wait(a, 40);
  Wait(b, 5);
  EXPECT_EQ(code, 1) << Read(a.log);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 30);
  const std::string log = Read(a.log);
  EXPECT_TRUE(log.find("lost the connection to a peer") != std::string::npos ||
              log.find("did not reach") != std::string::npos)
      << log;
}

TEST(DistributedTrainTest, ARankThatHangsEndsTheOtherAfterDistTimeout) {
  const std::string out = Dir("hung");
  const std::vector<std::string> args =
      Common(DataFile(), out, {{"--epochs", "400"}, {"--dist-timeout", "3"}});
  const int port = FreePort();
  Process a = Spawn(args, RankEnv(0, 2, port), Dir("hung-rank0.log"));
  Process b = Spawn(args, RankEnv(1, 2, port), Dir("hung-rank1.log"));
  ASSERT_TRUE(WaitForLine(out + "/train.jsonl", 60)) << Read(a.log);
  kill(b.pid, SIGSTOP);  // alive, connections open, never answering
  const Clock::time_point start = Clock::now();
  const int code = Wait(a, 30);
  const double waited =
      std::chrono::duration<double>(Clock::now() - start).count();
  kill(b.pid, SIGKILL);
  Wait(b, 5);
  EXPECT_EQ(code, 1) << Read(a.log);
  EXPECT_LT(waited, 15);
  EXPECT_NE(Read(a.log).find("did not reach"), std::string::npos)
      << Read(a.log);
  EXPECT_NE(Read(a.log).find("within 3 s"), std::string::npos) << Read(a.log);
}

TEST(DistributedTrainTest, AStopOnRank1StopsBothAndTheRunResumesInOneProcess) {
  const std::string out = Dir("stop");
  const int port = FreePort();
  Process a = Spawn(Long(out), RankEnv(0, 2, port), Dir("stop-rank0.log"));
  Process b = Spawn(Long(out), RankEnv(1, 2, port), Dir("stop-rank1.log"));
  ASSERT_TRUE(WaitForLine(out + "/train.jsonl", 60)) << Read(a.log);
  kill(b.pid, SIGTERM);
  const int cb = Wait(b, 30), ca = Wait(a, 30);
  ASSERT_EQ(ca, 0) << Read(a.log);
  ASSERT_EQ(cb, 0) << Read(b.log);
  const std::string log = Read(a.log);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      log, m,
      std::regex("continue with --resume (\\S+stopped-e(\\d+)-s\\d+\\.mugl)")))
      << log;
  const std::string stopped = m[1];
  const int epoch = std::stoi(m[2]);
  EXPECT_TRUE(Exists(stopped));
  EXPECT_TRUE(Exists(stopped + ".state"));
  Checkpoint c = *ReadCheckpoint(stopped);
  EXPECT_EQ(c.manifest.provenance.details["world_size"], 2);

  // One process continues it (to the end of its epoch + 1).
  Process resumed = Spawn(
      {"--resume", stopped, "--epochs", std::to_string(epoch + 1), "--quiet"},
      {}, Dir("resume.log"));
  ASSERT_EQ(Wait(resumed, 60), 0) << Read(resumed.log);
  Checkpoint f = *ReadCheckpoint(out + "/final.mugl");
  EXPECT_EQ(f.manifest.provenance.details["world_size"], 1);
  EXPECT_EQ(f.manifest.provenance.details["epoch"], epoch + 1);
}

TEST(DistributedTrainTest, ADataFileChangedDuringTheRunStopsItAndSavesNothing) {
  const std::string out = Dir("changed");
  const std::string data = Dir("changed.h5");
  ASSERT_EQ(system(("cp " + DataFile() + " " + data).c_str()), 0);
  const std::vector<std::string> args = Common(
      data, out,
      {{"--epochs", "400"}, {"--save-every", "1"}, {"--dist-timeout", "20"}});
  const int port = FreePort();
  Process a = Spawn(args, RankEnv(0, 2, port), Dir("changed-rank0.log"));
  Process b = Spawn(args, RankEnv(1, 2, port), Dir("changed-rank1.log"));
  ASSERT_TRUE(WaitForLine(out + "/train.jsonl", 60)) << Read(a.log);
  // Another data set of the same size in its place.
  const std::string other = MakeData("changed-other.h5", 7);
  ASSERT_EQ(rename(other.c_str(), data.c_str()), 0);
  const int ca = Wait(a, 60), cb = Wait(b, 60);
  EXPECT_EQ(ca, 1) << Read(a.log);
  EXPECT_EQ(cb, 1) << Read(b.log);
  EXPECT_NE(
      Read(a.log).find("the data file " + data + " changed during the run"),
      std::string::npos)
      << Read(a.log);
  // The epochs logged each have their checkpoint; none after the change.
  std::istringstream log(Read(out + "/train.jsonl"));
  int epochs = 0;
  for (std::string line; std::getline(log, line);) ++epochs;
  char next[64];
  snprintf(next, sizeof(next), "/epoch-%04d.mugl", epochs + 1);
  EXPECT_FALSE(Exists(out + next));
  EXPECT_FALSE(Exists(out + "/final.mugl"));
}

}  // namespace
}  // namespace mugl
