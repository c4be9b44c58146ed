#include "train/dataset.h"

#include <hdf5.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "motion/file_io.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

constexpr int kT = DatasetDims::kFrames;

// Owns one HDF5 identifier.
class H5Id {
 public:
  using Closer = herr_t (*)(hid_t);
  H5Id(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  ~H5Id() {
    if (id_ >= 0) closer_(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  Closer closer_;
};

// HDF5 prints its error stack to stderr by default; we report Status instead.
void SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::string Shape(const std::vector<hsize_t>& dims) {
  return absl::StrCat("(", absl::StrJoin(dims, ", "), ")");
}

struct Spec {
  const char* name;
  std::vector<hsize_t> trailing;  // expected dims after N
};

const Spec kSpecs[] = {
    {"rot6d", {kT, DatasetDims::kPose}},
    {"mask", {kT, DatasetDims::kMask}},
    {"y", {DatasetDims::kClasses}},
    {"root", {kT, 2, 3}},
    {"seq", {kT}},
    {"mean_pose", {DatasetDims::kRestPose}},
};

std::string Expected(const Spec& spec) {
  std::string s = "(N";
  for (hsize_t d : spec.trailing) absl::StrAppend(&s, ", ", d);
  return s + ")";
}

// Bytes a dataset may decode to per byte it occupies in the file when it is
// stored through filters (compression): deflate's limit is about 1032:1.
// Stored plain, a dataset occupies at least its elements' bytes.
constexpr uint64_t kMaxFilterRatio = 1100;

// The shape and the layout come from the file: before anything is allocated
// for them, checks that the file holds the data a shape of `count` elements
// of the dataset's type needs (a forged N would otherwise overflow the
// element count or ask for terabytes), in the file itself (no external or
// virtual storage, which name other files).
absl::Status CheckStorage(hid_t set, hid_t type, const Spec& spec,
                          const std::vector<hsize_t>& dims, uint64_t count,
                          uint64_t file_bytes) {
  H5Id plist(H5Dget_create_plist(set), H5Pclose);
  const H5D_layout_t layout =
      plist.ok() ? H5Pget_layout(plist.get()) : H5D_LAYOUT_ERROR;
  if (layout != H5D_COMPACT && layout != H5D_CONTIGUOUS &&
      layout != H5D_CHUNKED) {
    return absl::InvalidArgumentError(
        absl::StrCat("dataset '", spec.name, "' has an unsupported layout (",
                     static_cast<int>(layout), ")"));
  }
  const int filters = H5Pget_nfilters(plist.get());
  if (H5Pget_external_count(plist.get()) != 0 || filters < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("dataset '", spec.name, "' is stored outside the file"));
  }
  const size_t element_bytes = H5Tget_size(type);
  const uint64_t stored = H5Dget_storage_size(set);
  const uint64_t ratio = filters > 0 ? kMaxFilterRatio : 1;
  if (element_bytes == 0 || stored > file_bytes ||
      count > stored * ratio / element_bytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("dataset '", spec.name, "' has shape ", Shape(dims),
                     " of ", element_bytes, "-byte elements, but holds ",
                     stored, " bytes in the file"));
  }
  return absl::OkStatus();
}

// Reads dataset `spec` of `file` (of `file_bytes` bytes) as floats, checking
// its shape; sets *n from its first dimension (or checks it against *n if
// already set).
absl::Status ReadFloats(hid_t file, uint64_t file_bytes, const Spec& spec,
                        int64_t* n, std::vector<float>* out) {
  if (H5Lexists(file, spec.name, H5P_DEFAULT) <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("no dataset '", spec.name, "'"));
  }
  H5Id set(H5Dopen2(file, spec.name, H5P_DEFAULT), H5Dclose);
  if (!set.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("'", spec.name, "' is not a readable dataset"));
  }
  H5Id space(H5Dget_space(set.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("dataset '", spec.name, "' has no simple shape"));
  }
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  bool good = rank == static_cast<int>(spec.trailing.size()) + 1;
  for (size_t i = 0; good && i < spec.trailing.size(); ++i) {
    good = dims[i + 1] == spec.trailing[i];
  }
  if (!good) {
    return absl::InvalidArgumentError(
        absl::StrCat("dataset '", spec.name, "' has shape ", Shape(dims),
                     ", expected ", Expected(spec)));
  }
  uint64_t count = 1;
  for (hsize_t d : dims) {
    if (d != 0 && count > std::numeric_limits<int64_t>::max() / d) {
      return absl::InvalidArgumentError(
          absl::StrCat("dataset '", spec.name, "' has shape ", Shape(dims),
                       ": too many elements"));
    }
    count *= d;
  }
  if (*n >= 0 && static_cast<int64_t>(dims[0]) != *n) {
    return absl::InvalidArgumentError(
        absl::StrCat("dataset '", spec.name, "' has ", dims[0],
                     " samples, dataset 'rot6d' has ", *n));
  }
  *n = static_cast<int64_t>(dims[0]);
  if (count == 0) {
    out->clear();
    return absl::OkStatus();
  }

  H5Id type(H5Dget_type(set.get()), H5Tclose);
  MUGL_RETURN_IF_ERROR(
      CheckStorage(set.get(), type.get(), spec, dims, count, file_bytes));
  out->assign(count, 0.0f);
  const H5T_class_t type_class = H5Tget_class(type.get());
  herr_t status = -1;
  if (type_class == H5T_INTEGER || type_class == H5T_FLOAT) {
    status = H5Dread(set.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                     out->data());
  } else if (type_class == H5T_ENUM && H5Tget_size(type.get()) == 1) {
    // h5py stores numpy booleans as a one-byte enum {FALSE = 0, TRUE = 1};
    // HDF5 converts enums only to enums, so read the raw bytes.
    H5Id native(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
    std::vector<signed char> bytes(count);
    status = H5Dread(set.get(), native.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                     bytes.data());
    for (size_t i = 0; i < count; ++i) (*out)[i] = bytes[i];
  } else {
    return absl::InvalidArgumentError(absl::StrCat(
        "dataset '", spec.name, "' does not hold numbers (HDF5 type class ",
        static_cast<int>(type_class), ")"));
  }
  if (status < 0) {
    return absl::DataLossError(
        absl::StrCat("could not read dataset '", spec.name, "'"));
  }
  return absl::OkStatus();
}

absl::Status SampleError(const char* dataset, int64_t sample,
                         absl::string_view what) {
  return absl::InvalidArgumentError(
      absl::StrCat("dataset '", dataset, "', sample ", sample, ": ", what));
}

absl::Status CheckFinite(const char* dataset, const std::vector<float>& v,
                         int64_t per_sample, int64_t per_frame) {
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      const int64_t sample = static_cast<int64_t>(i) / per_sample;
      std::string where;
      if (per_frame > 0) {
        where = absl::StrCat("frame ", (i % per_sample) / per_frame, ": ");
      }
      return SampleError(dataset, sample,
                         absl::StrCat(where, std::isnan(v[i]) ? "NaN" : "inf",
                                      " at element ", i % per_sample));
    }
  }
  return absl::OkStatus();
}

absl::Status WriteDataset(hid_t file, const char* name,
                          const std::vector<hsize_t>& dims, hid_t file_type,
                          hid_t memory_type, const void* data) {
  H5Id space(
      H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
      H5Sclose);
  // No object times in the file: the same data give the same bytes (and
  // the same SHA-256, which resume and the ranks compare).
  H5Id create(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!create.ok() || H5Pset_obj_track_times(create.get(), false) < 0) {
    return absl::InternalError("cannot make a dataset creation list");
  }
  H5Id set(H5Dcreate2(file, name, file_type, space.get(), H5P_DEFAULT,
                      create.get(), H5P_DEFAULT),
           H5Dclose);
  if (!space.ok() || !set.ok()) {
    return absl::InternalError(absl::StrCat("cannot create dataset ", name));
  }
  if (dims[0] > 0 && H5Dwrite(set.get(), memory_type, H5S_ALL, H5S_ALL,
                              H5P_DEFAULT, data) < 0) {
    return absl::InternalError(absl::StrCat("cannot write dataset ", name));
  }
  return absl::OkStatus();
}

}  // namespace

void MotionDataset::Resize(int64_t n) {
  size = n;
  const size_t s = static_cast<size_t>(n);
  rot6d.assign(s * kT * DatasetDims::kPose, 0.0f);
  mask.assign(s * kT * DatasetDims::kMask, 0.0f);
  labels.assign(s, 0);
  root.assign(s * kT * 6, 0.0f);
  seq.assign(s * kT, 0.0f);
  mean_pose.assign(s * DatasetDims::kRestPose, 0.0f);
  lengths.assign(s, 0);
}

void MotionDataset::ComputeLengths() {
  lengths.assign(static_cast<size_t>(size), 0);
  for (int64_t i = 0; i < size; ++i) {
    int count = 0;
    for (int t = 0; t < kT; ++t) {
      if (mask[(static_cast<size_t>(i) * kT + t) * DatasetDims::kMask] > 0.5f) {
        ++count;
      }
    }
    lengths[i] = count;
  }
}

absl::Status ValidateMotionDataset(const MotionDataset& d) {
  const size_t n = static_cast<size_t>(d.size);
  if (d.size < 0 || d.rot6d.size() != n * kT * DatasetDims::kPose ||
      d.mask.size() != n * kT * DatasetDims::kMask || d.labels.size() != n ||
      d.root.size() != n * kT * 6 || d.seq.size() != n * kT ||
      d.mean_pose.size() != n * DatasetDims::kRestPose) {
    return absl::InvalidArgumentError(
        absl::StrCat("dataset arrays do not match its size ", d.size));
  }
  MUGL_RETURN_IF_ERROR(CheckFinite("rot6d", d.rot6d, kT * DatasetDims::kPose,
                                   DatasetDims::kPose));
  MUGL_RETURN_IF_ERROR(
      CheckFinite("mask", d.mask, kT * DatasetDims::kMask, DatasetDims::kMask));
  MUGL_RETURN_IF_ERROR(CheckFinite("root", d.root, kT * 6, 6));
  MUGL_RETURN_IF_ERROR(CheckFinite("seq", d.seq, kT, 1));
  MUGL_RETURN_IF_ERROR(
      CheckFinite("mean_pose", d.mean_pose, DatasetDims::kRestPose, 0));
  for (int64_t i = 0; i < d.size; ++i) {
    if (d.labels[i] < 0 || d.labels[i] >= DatasetDims::kClasses) {
      return SampleError(
          "y", i,
          absl::StrCat("class ", d.labels[i], " is out of range [0, 119]"));
    }
    int length = 0;
    for (int t = 0; t < kT; ++t) {
      const float* m = d.mask.data() +
                       (static_cast<size_t>(i) * kT + t) * DatasetDims::kMask;
      for (int k = 0; k < DatasetDims::kMask; ++k) {
        if (m[k] != 0.0f && m[k] != 1.0f) {
          return SampleError("mask", i,
                             absl::StrCat("frame ", t, ": value ", m[k],
                                          " at element ", k, " (want 0 or 1)"));
        }
      }
      if (m[0] == 1.0f) ++length;
    }
    if (length < 1 || length > kT) {
      return SampleError("mask", i,
                         absl::StrCat("person 1 has ", length,
                                      " valid frames (want 1..", kT, ")"));
    }
    for (int t = 0; t < kT; ++t) {
      const float s = d.seq[static_cast<size_t>(i) * kT + t];
      if (s < 0.0f || s > 1.0f) {
        return SampleError(
            "seq", i,
            absl::StrCat("frame ", t, ": value ", s, " outside [0, 1]"));
      }
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<MotionDataset> ReadMotionDataset(const std::string& path) {
  struct stat info;
  if (stat(path.c_str(), &info) != 0) {
    return absl::NotFoundError(absl::StrCat(path, ": no such file"));
  }
  SilenceHdf5();
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": not an HDF5 file"));
  }
  H5Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": cannot open"));
  }
  auto with_path = [&](const absl::Status& s) {
    return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
  };
  MotionDataset d;
  int64_t n = -1;
  std::vector<float> y;
  std::vector<float>* targets[] = {&d.rot6d, &d.mask, &y,
                                   &d.root,  &d.seq,  &d.mean_pose};
  for (int k = 0; k < 6; ++k) {
    absl::Status s = ReadFloats(file.get(), static_cast<uint64_t>(info.st_size),
                                kSpecs[k], &n, targets[k]);
    if (!s.ok()) return with_path(s);
  }
  d.size = n;
  d.labels.resize(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    int hot = -1, ones = 0;
    for (int c = 0; c < DatasetDims::kClasses; ++c) {
      const float v = y[static_cast<size_t>(i) * DatasetDims::kClasses + c];
      if (v == 1.0f) {
        hot = c;
        ++ones;
      } else if (v != 0.0f) {
        return with_path(SampleError(
            "y", i,
            absl::StrCat("value ", v, " at class ", c, " (want one-hot)")));
      }
    }
    if (ones != 1) {
      return with_path(SampleError(
          "y", i, absl::StrCat(ones, " ones in the row (want one-hot)")));
    }
    d.labels[i] = hot;
  }
  absl::Status valid = ValidateMotionDataset(d);
  if (!valid.ok()) return with_path(valid);
  d.ComputeLengths();
  return d;
}

absl::Status WriteMotionDataset(const std::string& path,
                                const MotionDataset& d) {
  MUGL_RETURN_IF_ERROR(ValidateMotionDataset(d));
  SilenceHdf5();
  // libhdf5 writes to a path: it writes the staged temporary, which the
  // writer then renames over `path` (and removes on any failure).
  absl::StatusOr<AtomicFileWriter> writer = AtomicFileWriter::Create(path);
  if (!writer.ok()) return absl::InternalError(writer.status().message());
  const std::string& tmp = writer->temp_path();
  const hsize_t n = static_cast<hsize_t>(d.size);
  absl::Status status;
  {
    H5Id file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
              H5Fclose);
    if (!file.ok()) {
      return absl::InternalError(absl::StrCat(tmp, ": cannot create"));
    }
    std::vector<unsigned char> mask(d.mask.size());
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = d.mask[i] > 0.5f;
    std::vector<unsigned char> y(n * DatasetDims::kClasses, 0);
    for (hsize_t i = 0; i < n; ++i) {
      y[i * DatasetDims::kClasses + d.labels[i]] = 1;
    }
    const hid_t f32 = H5T_IEEE_F32LE, u8 = H5T_STD_U8LE;
    status.Update(WriteDataset(file.get(), "rot6d", {n, kT, 288}, f32,
                               H5T_NATIVE_FLOAT, d.rot6d.data()));
    status.Update(WriteDataset(file.get(), "mask", {n, kT, 144}, u8,
                               H5T_NATIVE_UCHAR, mask.data()));
    status.Update(WriteDataset(file.get(), "y", {n, 120}, u8, H5T_NATIVE_UCHAR,
                               y.data()));
    status.Update(WriteDataset(file.get(), "root", {n, kT, 2, 3}, f32,
                               H5T_NATIVE_FLOAT, d.root.data()));
    status.Update(WriteDataset(file.get(), "seq", {n, kT}, f32,
                               H5T_NATIVE_FLOAT, d.seq.data()));
    status.Update(WriteDataset(file.get(), "mean_pose", {n, 144}, f32,
                               H5T_NATIVE_FLOAT, d.mean_pose.data()));
    if (status.ok() && H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) {
      status = absl::InternalError(absl::StrCat(tmp, ": cannot flush"));
    }
  }
  if (!status.ok()) return status;
  status = writer->Commit();
  if (!status.ok()) return absl::InternalError(status.message());
  return absl::OkStatus();
}

absl::StatusOr<int64_t> PeekMotionDatasetSize(const std::string& path) {
  SilenceHdf5();
  H5Id file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) {
    return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  }
  H5Id set(H5Dopen2(file.get(), "rot6d", H5P_DEFAULT), H5Dclose);
  if (!set.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": no rot6d"));
  }
  H5Id space(H5Dget_space(set.get()), H5Sclose);
  hsize_t dims[8];
  if (H5Sget_simple_extent_ndims(space.get()) < 1 ||
      H5Sget_simple_extent_ndims(space.get()) > 8) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": bad rot6d"));
  }
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  if (dims[0] > static_cast<hsize_t>(std::numeric_limits<int64_t>::max())) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": bad rot6d"));
  }
  return static_cast<int64_t>(dims[0]);
}

}  // namespace mugl
