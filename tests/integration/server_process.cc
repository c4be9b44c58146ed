#include "tests/integration/server_process.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "absl/time/clock.h"

namespace mugl::testing {

const char kServerBinary[] = MUGL_BINARY_DIR "/server/mugl-server";

ServerProcess::ServerProcess(const std::vector<std::string>& args) {
  int out[2];
  if (::pipe(out) != 0) return;
  pid_ = ::fork();
  if (pid_ == 0) {
    ::dup2(out[1], STDOUT_FILENO);
    ::close(out[0]);
    ::close(out[1]);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(kServerBinary));
    for (const std::string& a : args) {
      argv.push_back(const_cast<char*>(a.c_str()));
    }
    argv.push_back(nullptr);
    ::execv(kServerBinary, argv.data());
    ::_exit(127);
  }
  ::close(out[1]);
  stdout_ = ::fdopen(out[0], "r");
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0 && !exited_) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  if (stdout_ != nullptr) std::fclose(stdout_);
}

std::string ServerProcess::ReadLine() {
  char buffer[4096];
  if (stdout_ == nullptr ||
      std::fgets(buffer, sizeof(buffer), stdout_) == nullptr) {
    return "";
  }
  return buffer;
}

int ServerProcess::Wait(absl::Duration timeout) {
  const absl::Time until = absl::Now() + timeout;
  while (absl::Now() < until) {
    int status = 0;
    const pid_t done = ::waitpid(pid_, &status, WNOHANG);
    if (done == pid_) {
      exited_ = true;
      return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    absl::SleepFor(absl::Milliseconds(20));
  }
  return -1;
}

void ServerProcess::Signal(int signal) { ::kill(pid_, signal); }

int PortFrom(const std::string& line, const std::string& key) {
  for (absl::string_view part : absl::StrSplit(line, ' ')) {
    if (absl::StartsWith(part, key + "=")) {
      int port = 0;
      if (absl::SimpleAtoi(absl::StripSuffix(part.substr(key.size() + 1), "\n"),
                           &port)) {
        return port;
      }
    }
  }
  return 0;
}

int64_t ResidentBytes(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (absl::StartsWith(line, "VmRSS:")) {
      int64_t kib = 0;
      std::vector<absl::string_view> fields =
          absl::StrSplit(line, ' ', absl::SkipEmpty());
      if (fields.size() >= 2 && absl::SimpleAtoi(fields[1], &kib)) {
        return kib * 1024;
      }
    }
  }
  return -1;
}

}  // namespace mugl::testing
