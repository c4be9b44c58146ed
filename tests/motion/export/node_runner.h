// Runs the exporter tests' node scripts (tests/client/node, installed by
// scripts/setup with `npm ci` from the lock file) and reads their JSON output.
// Test-only; each call starts its own node process; thread-compatible.
#ifndef MUGL_TESTS_MOTION_EXPORT_NODE_RUNNER_H_
#define MUGL_TESTS_MOTION_EXPORT_NODE_RUNNER_H_

#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"

namespace mugl::testing {

// The folder of the node scripts and their node_modules.
inline std::string NodeScriptsDir() {
  return std::string(MUGL_SOURCE_DIR) + "/tests/client/node";
}

// Whether node runs and npm package `package` is installed there.
inline bool HaveNodePackage(const std::string& package) {
  struct stat info;
  const std::string manifest =
      NodeScriptsDir() + "/node_modules/" + package + "/package.json";
  return stat(manifest.c_str(), &info) == 0 &&
         std::system("node --version > /dev/null 2>&1") == 0;
}

// Runs `node <script> <args...>` (script relative to NodeScriptsDir()) and
// parses its standard output as JSON; adds a test failure and returns null
// if node fails or prints something else.
inline nlohmann::json RunNodeScript(const std::string& script,
                                    const std::vector<std::string>& args) {
  std::string command =
      absl::StrCat("node '", NodeScriptsDir(), "/", script, "'");
  for (const std::string& arg : args) absl::StrAppend(&command, " '", arg, "'");
  absl::StrAppend(&command, " 2>&1");
  std::FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return nullptr;
  std::string out;
  char buffer[65536];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) {
    out.append(buffer, n);
  }
  const int status = pclose(pipe);
  nlohmann::json json = nlohmann::json::parse(out, nullptr, false);
  if (status != 0 || json.is_discarded()) {
    ADD_FAILURE() << script << " failed: " << out.substr(0, 2000);
    return nullptr;
  }
  return json;
}

}  // namespace mugl::testing

#endif  // MUGL_TESTS_MOTION_EXPORT_NODE_RUNNER_H_
