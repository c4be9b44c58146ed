// Replays every input kept in fuzz/regressions/<fuzzer>/ (crashes the fuzzers
// once found, since fixed) through the same parsers, so they stay fixed.
#include <dirent.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "model/checkpoint.h"
#include "model/manifest.h"
#include "model/npy.h"
#include "model/torch_file_reader.h"

namespace mugl {
namespace {

std::vector<std::string> Inputs(const std::string& fuzzer) {
  const std::string dir =
      std::string(MUGL_SOURCE_DIR) + "/fuzz/regressions/" + fuzzer;
  std::vector<std::string> paths;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* entry = readdir(d)) {
      const std::string name = entry->d_name;
      if (name[0] != '.') paths.push_back(dir + "/" + name);
    }
    closedir(d);
  }
  return paths;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

TEST(FuzzRegressionTest, TorchFiles) {
  for (const std::string& path : Inputs("torch_file_fuzzer")) {
    SCOPED_TRACE(path);
    (void)ParseTorchStateDict(Slurp(path));
  }
}

TEST(FuzzRegressionTest, Npy) {
  for (const std::string& path : Inputs("npy_fuzzer")) {
    SCOPED_TRACE(path);
    auto array = ParseNpy(Slurp(path));
    if (array.ok()) (void)NpyAsFloats(*array);
  }
}

TEST(FuzzRegressionTest, Checkpoints) {
  for (const std::string& path : Inputs("checkpoint_fuzzer")) {
    SCOPED_TRACE(path);
    (void)ParseCheckpoint(Slurp(path));
  }
}

TEST(FuzzRegressionTest, Manifests) {
  for (const std::string& path : Inputs("manifest_fuzzer")) {
    SCOPED_TRACE(path);
    (void)ParseManifestJson(Slurp(path));
  }
}

}  // namespace
}  // namespace mugl
