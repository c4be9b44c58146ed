// Writes small valid inputs for each fuzzer into <dir>/<fuzzer>/: a native
// checkpoint with a few tensors, a manifest, .npy files, small synthetic
// SMPL-X body models (.npz, stored and deflated), a two-sample HDF5
// training file as our writer makes it and the same compressed in chunks
// with h5py's boolean type for y, GenerateRequest messages. scripts/fuzz
// adds the published release's real files when they are present.
#include <hdf5.h>
#include <sys/stat.h>
#include <torch/types.h>

#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "model/checkpoint.h"
#include "model/random_checkpoint.h"
#include "motion/npy.h"
#include "mugl/v1/motion.pb.h"
#include "tests/motion/body/synthetic_body_model.h"
#include "train/dataset.h"

namespace {

void Write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// One dataset of `file`, deflated in chunks of one sample, from `data`
// (`memory_type` elements) stored as `file_type`.
void WriteDeflated(hid_t file, const char* name, std::vector<hsize_t> dims,
                   hid_t file_type, hid_t memory_type, const void* data) {
  hid_t space =
      H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  std::vector<hsize_t> chunk = dims;
  chunk[0] = 1;
  H5Pset_chunk(plist, static_cast<int>(chunk.size()), chunk.data());
  H5Pset_deflate(plist, 6);
  hid_t set =
      H5Dcreate2(file, name, file_type, space, H5P_DEFAULT, plist, H5P_DEFAULT);
  H5Dwrite(set, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(set);
  H5Pclose(plist);
  H5Sclose(space);
}

// `d` as h5py writes it with compression="gzip" and boolean arrays for mask
// and y (a one-byte enum FALSE = 0, TRUE = 1).
void WriteCompressedDataset(const std::string& path,
                            const mugl::MotionDataset& d) {
  using mugl::DatasetDims;
  const hsize_t n = static_cast<hsize_t>(d.size);
  const hsize_t t = DatasetDims::kFrames;
  hid_t boolean = H5Tenum_create(H5T_NATIVE_SCHAR);
  const signed char no = 0, yes = 1;
  H5Tenum_insert(boolean, "FALSE", &no);
  H5Tenum_insert(boolean, "TRUE", &yes);
  std::vector<signed char> mask(d.mask.begin(), d.mask.end());
  std::vector<signed char> y(n * DatasetDims::kClasses, 0);
  for (hsize_t i = 0; i < n; ++i)
    y[i * DatasetDims::kClasses + d.labels[i]] = 1;
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  WriteDeflated(file, "rot6d", {n, t, DatasetDims::kPose}, H5T_IEEE_F32LE,
                H5T_NATIVE_FLOAT, d.rot6d.data());
  WriteDeflated(file, "mask", {n, t, DatasetDims::kMask}, boolean, boolean,
                mask.data());
  WriteDeflated(file, "y", {n, DatasetDims::kClasses}, boolean, boolean,
                y.data());
  WriteDeflated(file, "root", {n, t, 2, 3}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
                d.root.data());
  WriteDeflated(file, "seq", {n, t}, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
                d.seq.data());
  WriteDeflated(file, "mean_pose", {n, DatasetDims::kRestPose}, H5T_IEEE_F32LE,
                H5T_NATIVE_FLOAT, d.mean_pose.data());
  H5Fclose(file);
  H5Tclose(boolean);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  for (const char* sub :
       {"checkpoint_fuzzer", "manifest_fuzzer", "npy_fuzzer", "npz_fuzzer",
        "body_model_fuzzer", "torch_file_fuzzer", "dataset_fuzzer",
        "request_fuzzer", "json_request_fuzzer", "smplx_dataset_fuzzer",
        "timeline_request_fuzzer"}) {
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
  Write(dir + "/npy_fuzzer/text.npy",
        mugl::SerializeNpyUnicodeScalar("neutral"));
  // Small SMPL-X models (55 vertices, float32), stored and deflated, which
  // also seed the .npz reader.
  mugl::testing::SyntheticModelOptions body;
  body.num_vertices = 55;
  body.num_faces = 20;
  body.num_shape_dirs = 2;
  body.float32 = true;
  for (bool deflate : {false, true}) {
    body.deflate = deflate;
    const std::string name = deflate ? "deflated.npz" : "stored.npz";
    const std::string model = mugl::testing::SyntheticSmplxModelNpz(1, body);
    Write(dir + "/body_model_fuzzer/" + name, model);
    Write(dir + "/npz_fuzzer/" + name, model);
  }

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
  const std::string compressed = dir + "/dataset_fuzzer/two-gzip-bool.h5";
  WriteCompressedDataset(compressed, dataset);
  absl::StatusOr<mugl::MotionDataset> back =
      mugl::ReadMotionDataset(compressed);
  if (!back.ok() || back->labels != dataset.labels ||
      back->mask != dataset.mask) {
    std::cerr << compressed << " does not read back: " << back.status() << "\n";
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

  // mugl-dataset: a manifest and a small SMPL-X motion file with our keys.
  Write(dir + "/smplx_dataset_fuzzer/manifest.tsv",
        "# class\tperson1\tperson2\tstart\tend\n"
        "hugging\ta_p1.npz\ta_p2.npz\n3\tb.npz\t-\t0.5\t2\n");
  {
    std::vector<double> poses(2 * 165, 0.01), trans(2 * 3, 0.5), betas(10, 0.0),
        rest(24 * 3, 0.1);
    const double fps = 30.0;
    auto f8 = [](const std::vector<int64_t>& shape,
                 const std::vector<double>& v) {
      return mugl::SerializeNpy("<f8", shape, v.data(), v.size() * 8);
    };
    absl::StatusOr<std::string> npz = mugl::SerializeNpz(
        {{"poses", f8({2, 165}, poses)},
         {"trans", f8({2, 3}, trans)},
         {"betas", f8({10}, betas)},
         {"mocap_frame_rate", f8({}, {fps})},
         {"mugl_rest_joints", f8({24, 3}, rest)},
         {"mugl_metadata",
          mugl::SerializeNpyUnicodeScalar(
              "{\"schema\": \"mugl.smplx.v1\", \"up\": \"z\", \"fps\": 30, "
              "\"num_frames\": 2, \"person\": 1, "
              "\"camera_centre\": [0.1, -0.3, 2.8]}")}});
    if (npz.ok()) Write(dir + "/smplx_dataset_fuzzer/motion.npz", *npz);
  }

  Write(dir + "/json_request_fuzzer/by_id",
        "{\"classId\":3,\"count\":2,\"seed\":\"7\"}");
  Write(dir + "/json_request_fuzzer/by_name_all_options",
        "{\"class_name\":\"Class_055\",\"count\":1,\"seed\":7,"
        "\"viewpoint\":2,\"frame\":\"COORDINATE_FRAME_Y_UP_CENTERED\","
        "\"upsample\":true,\"includeRotations\":true}");
  Write(dir + "/timeline_request_fuzzer/three_segments",
        "{\"segments\":[{\"classId\":55,\"seconds\":3},"
        "{\"className\":\"class_003\"},{\"classId\":19,\"frames\":9}],"
        "\"seed\":\"7\",\"upsample\":true,\"includeRotations\":true}");
  Write(dir + "/timeline_request_fuzzer/one_person_y_up",
        "{\"segments\":[{\"classId\":3,\"seconds\":1.5}],"
        "\"frame\":\"COORDINATE_FRAME_Y_UP_CENTERED\"}");
  return 0;
}
