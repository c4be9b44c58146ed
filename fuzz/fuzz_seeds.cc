// Writes small valid inputs for each fuzzer into <dir>/<fuzzer>/: a native
// checkpoint with a few tensors, a manifest, .npy files. scripts/fuzz adds the
// published release's real files when they are present.
#include <sys/stat.h>

#include <fstream>
#include <iostream>
#include <string>

#include "model/checkpoint.h"
#include "model/npy.h"
#include "model/random_checkpoint.h"

namespace {

void Write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  for (const char* sub : {"checkpoint_fuzzer", "manifest_fuzzer", "npy_fuzzer",
                          "torch_file_fuzzer"}) {
    mkdir((dir + "/" + sub).c_str(), 0755);
  }
  mugl::Checkpoint small;
  small.manifest = mugl::SyntheticManifest("fuzz-seed");
  small.weights = {{"a", torch::arange(6, torch::kFloat32).view({2, 3})},
                   {"b", torch::tensor(int64_t{7})},
                   {"c", torch::zeros({0}, torch::kFloat32)}};
  Write(dir + "/checkpoint_fuzzer/small.mugl",
        mugl::SerializeCheckpoint(small));
  Write(dir + "/manifest_fuzzer/synthetic.json",
        mugl::ManifestToJson(small.manifest).dump());
  const float values[6] = {1, 2, 3, 4, 5, 6};
  Write(dir + "/npy_fuzzer/floats.npy",
        mugl::SerializeNpyFloat({2, 3}, values));
  const int64_t longs[3] = {1, -2, 3};
  Write(dir + "/npy_fuzzer/longs.npy",
        mugl::SerializeNpy("<i8", {3}, longs, sizeof(longs)));
  return 0;
}
