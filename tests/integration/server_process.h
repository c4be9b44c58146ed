// The mugl-server binary as a child process, for tests that need the real
// process (signals, its allocator settings, its resident memory): started
// with arguments, its stdout read line by line, waited for with a bound, and
// killed (only it, by its PID) when the object goes.
//
// Thread-compatible: one thread uses a ServerProcess.
#ifndef MUGL_TESTS_INTEGRATION_SERVER_PROCESS_H_
#define MUGL_TESTS_INTEGRATION_SERVER_PROCESS_H_

#include <sys/types.h>

#include <cstdio>
#include <string>
#include <vector>

#include "absl/time/time.h"

namespace mugl::testing {

// The binary of this build tree.
extern const char kServerBinary[];

// A child process with its stdout on a pipe.
class ServerProcess {
 public:
  explicit ServerProcess(const std::vector<std::string>& args);
  ~ServerProcess();  // SIGKILL and reap, if it has not exited
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  // The next line of the child's stdout ("" at end of file).
  std::string ReadLine();
  // Waits up to `timeout` for the child to exit; its exit code, or -1 on
  // timeout or death by signal.
  int Wait(absl::Duration timeout);
  void Signal(int signal);
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  FILE* stdout_ = nullptr;
  bool exited_ = false;
};

// "mugl-server listening port=1 admin_port=2 metrics_port=3" -> the value of
// `key`, 0 if absent.
int PortFrom(const std::string& line, const std::string& key);

// The resident set size of process `pid` in bytes (VmRSS of
// /proc/PID/status), or -1.
int64_t ResidentBytes(pid_t pid);

}  // namespace mugl::testing

#endif  // MUGL_TESTS_INTEGRATION_SERVER_PROCESS_H_
