// Runs a command line through the shell for the tests that drive a built
// tool (mugl-train, mugl-eval, mugl-dataset): its exit code and what it
// printed. Header-only; any test may include it; not thread-safe with
// respect to the output string.
#ifndef MUGL_TESTS_COMMON_RUN_SHELL_H_
#define MUGL_TESTS_COMMON_RUN_SHELL_H_

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace mugl {

// `command`'s stdout appended to *output; its exit code, -1 if it did not
// exit normally.
inline int RunShellStdout(const std::string& command, std::string* output) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) {
    output->append(buffer.data(), n);
  }
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// As RunShellStdout, with stderr in *output too.
inline int RunShell(const std::string& command, std::string* output) {
  return RunShellStdout(command + " 2>&1", output);
}

}  // namespace mugl

#endif  // MUGL_TESTS_COMMON_RUN_SHELL_H_
