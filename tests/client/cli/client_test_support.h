// Helpers for the end-to-end tests of mugl-client and mugl-loadgen: small
// random checkpoints, temporary folders, running the built tools as
// subprocesses with their output captured, a free port, files, and scraping
// the server's Prometheus endpoint over plain HTTP. Torch-free header; the
// one LibTorch TU is client_test_support.cc.
//
// Who may call it: tests under tests/client/cli and tests/client/loadgen.
// Functions are thread-safe (no shared state) except where noted.
#ifndef MUGL_TESTS_CLIENT_CLI_CLIENT_TEST_SUPPORT_H_
#define MUGL_TESTS_CLIENT_CLI_CLIENT_TEST_SUPPORT_H_

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace mugl::testing {

// A new empty folder under $TMPDIR (or /tmp).
std::string NewTempDir(const std::string& prefix);

// Writes MakeRandomCheckpoint(SyntheticManifest(version), seed) to `path`.
absl::Status WriteRandomCheckpoint(const std::string& path,
                                   const std::string& version, uint64_t seed);

// A built tool: MUGL_BINARY_DIR + "/" + relative, e.g.
// "client/cli/mugl-client".
std::string BuiltTool(const std::string& relative);

struct CommandResult {
  int exit_code = -1;  // -1 if it did not exit normally
  std::string out;
  std::string err;
};

// Runs `argv` (argv[0] a path) with stdout and stderr captured; no shell.
CommandResult RunCommand(const std::vector<std::string>& argv);

// A started subprocess whose stdout goes to a pipe the caller reads.
struct Subprocess {
  pid_t pid = -1;
  int stdout_fd = -1;
};
Subprocess StartSubprocess(const std::vector<std::string>& argv);
// Reads stdout lines until one starts with `prefix` (or EOF / timeout);
// returns it, or "" if none came.
std::string ReadLineStartingWith(const Subprocess& process,
                                 const std::string& prefix,
                                 double timeout_seconds);

// A TCP port on 127.0.0.1 that nothing listened on a moment ago.
int UnusedPort();

absl::StatusOr<std::string> ReadWholeFile(const std::string& path);
// Names of the regular files in `dir`, sorted.
std::vector<std::string> ListFiles(const std::string& dir);

// The body of GET http://127.0.0.1:<port><path>.
absl::StatusOr<std::string> HttpGet(int port, const std::string& path);

// The value of the Prometheus sample whose name is `name` and whose labels
// include every pair of `labels` (a sum over all matching samples), or 0.
double MetricValue(const std::string& exposition, const std::string& name,
                   const std::map<std::string, std::string>& labels = {});

}  // namespace mugl::testing

#endif  // MUGL_TESTS_CLIENT_CLI_CLIENT_TEST_SUPPORT_H_
