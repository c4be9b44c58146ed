// Writes small valid inputs for each fuzzer into <dir>/<fuzzer>/: a native
// checkpoint with a few tensors, a manifest, .npy files, a two-sample HDF5
// training file, GenerateRequest messages. scripts/fuzz adds the published
// release's real files when they are present.
#include <sys/stat.h>

#include <fstream>
#include <iostream>
#include <string>

#include "model/checkpoint.h"
#include "model/dataset.h"
#include "model/npy.h"
#include "model/random_checkpoint.h"
#include "mugl/v1/motion.pb.h"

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
  for (const char* sub :
       {"checkpoint_fuzzer", "manifest_fuzzer", "npy_fuzzer",
        "torch_file_fuzzer", "dataset_fuzzer", "request_fuzzer"}) {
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

  mugl::MotionDataset dataset;
  dataset.Resize(2);
  for (int64_t n = 0; n < dataset.size; ++n) {
    dataset.labels[n] = static_cast<int>(n * 50);
    for (int t = 0; t < 10; ++t) {
      for (int k = 0; k < mugl::DatasetDims::kMask; ++k) {
        dataset.mask[(n * mugl::DatasetDims::kFrames + t) *
                         mugl::DatasetDims::kMask +
                     k] = 1;
      }
    }
  }
  dataset.ComputeLengths();
  const absl::Status written =
      mugl::WriteMotionDataset(dir + "/dataset_fuzzer/two.h5", dataset);
  if (!written.ok()) {
    std::cerr << written << "\n";
    return 1;
  }

  mugl::v1::GenerateRequest request;
  request.set_class_id(3);
  request.set_count(2);
  request.set_seed(7);
  Write(dir + "/request_fuzzer/by_id", request.SerializeAsString());
  request.set_class_name("Class_055");
  request.set_viewpoint(2);
  request.set_frame(mugl::v1::COORDINATE_FRAME_Y_UP_CENTERED);
  request.set_upsample(true);
  request.set_include_rotations(true);
  Write(dir + "/request_fuzzer/by_name_all_options",
        request.SerializeAsString());
  return 0;
}
