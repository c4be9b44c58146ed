// mugl-eval, the built tool: --json-out writes the JSON of --json to a file
// while the table stays on stdout (one evaluation for both), and a file it
// cannot write is an error that names it.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "model/checkpoint.h"
#include "model/random_checkpoint.h"
#include "nlohmann/json.hpp"
#include "tests/common/run_shell.h"
#include "tests/train/tiny_training_data.h"

namespace mugl {
namespace {

std::string Dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/eval_tool_test_" +
                          std::to_string(getpid()) + "_" + name;
  mkdir(dir.c_str(), 0755);
  return dir;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(EvalToolTest, JsonOutWritesTheJsonBesideTheTable) {
  const std::string dir = Dir("run");
  const std::string data = dir + "/data.h5";
  WriteTinyTrainingData(data, 5);
  const std::string a = dir + "/a.mugl", b = dir + "/b.mugl";
  ASSERT_TRUE(
      WriteCheckpoint(a, *MakeRandomCheckpoint(SyntheticManifest("a"), 3))
          .ok());
  ASSERT_TRUE(
      WriteCheckpoint(b, *MakeRandomCheckpoint(SyntheticManifest("b"), 4))
          .ok());
  const std::string tool = std::string(MUGL_BINARY_DIR) + "/tools/mugl-eval";
  const std::string common = tool + " --data " + data + " --threads 1 -c " + a +
                             " --name first -c " + b + " --name second";

  std::string table, json_stdout;
  ASSERT_EQ(
      RunShellStdout(common + " --json-out " + dir + "/eval.json", &table), 0)
      << table;
  EXPECT_NE(table.find("== first"), std::string::npos) << table;
  EXPECT_NE(table.find("summary"), std::string::npos) << table;
  ASSERT_EQ(RunShellStdout(common + " --json", &json_stdout), 0) << json_stdout;
  const std::string written = ReadText(dir + "/eval.json");
  EXPECT_EQ(written, json_stdout);
  nlohmann::json j = nlohmann::json::parse(written);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["name"], "first");
  EXPECT_EQ(j[1]["name"], "second");
  EXPECT_TRUE(j[1].contains("ratio_to_first"));
  EXPECT_GT(j[0]["mmd_a"]["mean"].get<double>(), 0.0);

  std::string refused;
  EXPECT_EQ(
      RunShell(common + " --json-out " + dir + "/no/such/dir/e.json", &refused),
      1);
  EXPECT_NE(refused.find("cannot write " + dir + "/no/such/dir/e.json"),
            std::string::npos)
      << refused;
}

}  // namespace
}  // namespace mugl
