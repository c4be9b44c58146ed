// Reproducer without any of our code: opens each of the six datasets of an
// HDF5 file and reads it whole as float, the libhdf5 calls train/dataset.cc
// makes. Built with the sanitizers in build-asan/ (fuzz/CMakeLists.txt), it
// shows that the files in this folder crash or leak inside libhdf5 itself:
//   build-asan/fuzz/hdf5_read_all fuzz/hdf5-known/<file>.h5
#include <hdf5.h>

#include <cstdio>
#include <initializer_list>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: hdf5_read_all FILE.h5\n");
    return 2;
  }
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(argv[1], H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) {
    std::printf("cannot open\n");
    return 1;
  }
  for (const char* name : {"rot6d", "mask", "y", "root", "seq", "mean_pose"}) {
    const hid_t set = H5Dopen2(file, name, H5P_DEFAULT);
    if (set < 0) {
      std::printf("%s: cannot open\n", name);
      continue;
    }
    const hid_t space = H5Dget_space(set);
    hsize_t dims[H5S_MAX_RANK];
    const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
    size_t count = 1;
    for (int i = 0; i < rank; ++i) count *= dims[i];
    herr_t status = -1;
    if (rank >= 0 && count <= (size_t{1} << 26)) {
      std::vector<float> values(count);
      status = H5Dread(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                       values.data());
    }
    std::printf("%s: %zu elements, H5Dread %d\n", name, count,
                static_cast<int>(status));
    H5Sclose(space);
    H5Dclose(set);
  }
  H5Fclose(file);
  return 0;
}
