#include "tests/motion/body/synthetic_body_model.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "motion/npy.h"
#include "motion/zip_archive.h"

namespace mugl::testing {
namespace {

constexpr int kJoints = 55;
constexpr int kPoseDirs = 486;

// A rough SMPL-X neutral rest skeleton (metres, y up, facing +z).
constexpr double kBodyJoints[24][3] = {{0, 0, 0},
                                       {0.06, -0.09, 0},
                                       {-0.06, -0.09, 0},
                                       {0, 0.11, -0.02},
                                       {0.10, -0.47, 0},
                                       {-0.10, -0.47, 0},
                                       {0, 0.25, 0},
                                       {0.09, -0.87, -0.04},
                                       {-0.09, -0.87, -0.04},
                                       {0, 0.30, 0.02},
                                       {0.12, -0.93, 0.08},
                                       {-0.12, -0.93, 0.08},
                                       {0, 0.51, -0.01},
                                       {0.07, 0.42, 0},
                                       {-0.07, 0.42, 0},
                                       {0, 0.64, 0.04},
                                       {0.17, 0.45, -0.01},
                                       {-0.17, 0.45, -0.01},
                                       {0.43, 0.44, -0.03},
                                       {-0.43, 0.44, -0.03},
                                       {0.68, 0.45, -0.03},
                                       {-0.68, 0.45, -0.03},
                                       {0, 0.60, 0.06},
                                       {0.03, 0.68, 0.10}};

std::vector<double> AllJoints(std::mt19937* rng) {
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);
  std::vector<double> j(kJoints * 3);
  for (int a = 0; a < 24; ++a) {
    for (int k = 0; k < 3; ++k) j[a * 3 + k] = kBodyJoints[a][k] + jitter(*rng);
  }
  const double right_eye[3] = {-0.03, 0.68, 0.10};
  for (int k = 0; k < 3; ++k) j[24 * 3 + k] = right_eye[k] + jitter(*rng);
  for (int side = 0; side < 2; ++side) {
    const int wrist = 20 + side;
    const double sign = side == 0 ? 1 : -1;
    for (int chain = 0; chain < 5; ++chain) {
      for (int s = 1; s <= 3; ++s) {
        const int joint = 25 + side * 15 + chain * 3 + (s - 1);
        const double offset[3] = {sign * (0.05 + 0.025 * s), 0,
                                  (chain - 2) * 0.02};
        for (int k = 0; k < 3; ++k) {
          j[joint * 3 + k] = j[wrist * 3 + k] + offset[k] + jitter(*rng) / 4;
        }
      }
    }
  }
  return j;
}

std::string Floats(const std::vector<int64_t>& shape,
                   const std::vector<double>& v, bool float32) {
  if (!float32) {
    return SerializeNpy("<f8", shape, v.data(), v.size() * sizeof(double));
  }
  std::vector<float> f(v.begin(), v.end());
  return SerializeNpy("<f4", shape, f.data(), f.size() * sizeof(float));
}

// An object array as numpy writes one: '|O', then a pickle (junk here).
std::string ObjectNpy() {
  std::string header = "{'descr': '|O', 'fortran_order': False, 'shape': (), }";
  header.append(64 - (10 + header.size() + 1) % 64, ' ');
  header += '\n';
  std::string bytes("\x93NUMPY\x01\x00", 8);
  bytes.push_back(static_cast<char>(header.size()));
  bytes.push_back(0);
  static constexpr char kPickle[] =
      "\x80\x02}q\x00(X\x06\x00\x00\x00pelvisq\x01K\x00u.\xff\xfe junk";
  return bytes + header + std::string(kPickle, sizeof(kPickle) - 1);
}

void PutLe(std::string* out, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out->push_back(static_cast<char>(v >> (8 * i)));
}

std::string RawDeflate(const std::string& bytes) {
  z_stream z;
  std::memset(&z, 0, sizeof(z));
  deflateInit2(&z, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
  std::string out(deflateBound(&z, bytes.size()), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = static_cast<uInt>(bytes.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

}  // namespace

std::vector<double> SyntheticRestJoints(uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<double> all = AllJoints(&rng);
  all.resize(24 * 3);
  return all;
}

std::vector<std::pair<std::string, std::string>> SyntheticSmplxArrays(
    uint32_t seed, const SyntheticModelOptions& options) {
  std::mt19937 rng(seed);
  const std::vector<double> joints = AllJoints(&rng);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_real_distribution<double> unit(0, 1);
  const int nv = options.num_vertices;

  // Vertex i hangs around joint i % 55 (so every joint, hands included,
  // has some).
  std::vector<double> v_template(static_cast<size_t>(nv) * 3);
  for (int i = 0; i < nv; ++i) {
    const int a = i % kJoints;
    for (int k = 0; k < 3; ++k) {
      v_template[i * 3 + k] =
          joints[a * 3 + k] + options.vertex_spread * u(rng);
    }
  }
  // At most four weights per vertex: its joint, that joint's parent and
  // grandparent, and one random joint.
  std::vector<double> weights(static_cast<size_t>(nv) * kJoints, 0.0);
  for (int i = 0; i < nv; ++i) {
    const int a = i % kJoints;
    std::vector<int> picks = {a};
    if (kSmplxParents[a] >= 0) picks.push_back(kSmplxParents[a]);
    if (picks.size() == 2 && kSmplxParents[picks[1]] >= 0 && i % 3 != 0) {
      picks.push_back(kSmplxParents[picks[1]]);
    }
    const int other = static_cast<int>(rng() % kJoints);
    if (i % 2 == 0 &&
        std::find(picks.begin(), picks.end(), other) == picks.end()) {
      picks.push_back(other);
    }
    double sum = 0;
    std::vector<double> w(picks.size());
    for (size_t p = 0; p < picks.size(); ++p) {
      w[p] = p == 0 ? 1.0 + unit(rng) : 0.05 + unit(rng) * 0.5;
      sum += w[p];
    }
    for (size_t p = 0; p < picks.size(); ++p) {
      weights[i * kJoints + picks[p]] = w[p] / sum;
    }
  }
  // Joint j regressed from (up to six of) its own vertices.
  std::vector<double> regressor(static_cast<size_t>(kJoints) * nv, 0.0);
  for (int j = 0; j < kJoints; ++j) {
    double sum = 0;
    int used = 0;
    for (int i = j; i < nv && used < 6; i += kJoints, ++used) {
      const double w = 0.2 + unit(rng);
      regressor[j * nv + i] = w;
      sum += w;
    }
    for (int i = 0; i < nv; ++i) regressor[j * nv + i] /= sum;
  }
  std::vector<double> shapedirs(static_cast<size_t>(nv) * 3 *
                                options.num_shape_dirs);
  for (double& x : shapedirs) x = 0.01 * u(rng);
  std::vector<double> posedirs(static_cast<size_t>(nv) * 3 * kPoseDirs);
  for (double& x : posedirs) x = 0.001 * u(rng);
  std::string posedirs_npy;
  if (options.posedirs_transposed) {
    std::vector<double> rows(posedirs.size());
    const size_t n = static_cast<size_t>(nv) * 3;
    for (size_t i = 0; i < n; ++i) {
      for (int p = 0; p < kPoseDirs; ++p) {
        rows[p * n + i] = posedirs[i * kPoseDirs + p];
      }
    }
    posedirs_npy = Floats({kPoseDirs, nv * 3}, rows, options.float32);
  } else {
    posedirs_npy = Floats({nv, 3, kPoseDirs}, posedirs, options.float32);
  }
  // Faces between vertices of one joint (three apart by 55).
  std::vector<uint32_t> faces(static_cast<size_t>(options.num_faces) * 3);
  for (int f = 0; f < options.num_faces; ++f) {
    const int a = static_cast<int>(rng() % nv);
    const int b = (a + kJoints) % nv;
    int c = (a + 2 * kJoints) % nv;
    if (c == a || c == b) c = (a + 1) % nv;
    faces[f * 3] = a;
    faces[f * 3 + 1] = b;
    faces[f * 3 + 2] = c;
  }
  std::string tree;
  if (options.root_parent_minus_one) {
    std::vector<int64_t> t(2 * kJoints);
    for (int j = 0; j < kJoints; ++j) {
      t[j] = kSmplxParents[j];
      t[kJoints + j] = j;
    }
    tree = SerializeNpy("<i8", {2, kJoints}, t.data(), t.size() * 8);
  } else {
    std::vector<uint32_t> t(2 * kJoints);
    for (int j = 0; j < kJoints; ++j) {
      t[j] = static_cast<uint32_t>(kSmplxParents[j]);  // -1: 2^32 - 1
      t[kJoints + j] = j;
    }
    tree = SerializeNpy("<u4", {2, kJoints}, t.data(), t.size() * 4);
  }
  const bool f32 = options.float32;
  return {
      {"joint2num", ObjectNpy()},
      {"v_template", Floats({nv, 3}, v_template, f32)},
      {"shapedirs", Floats({nv, 3, options.num_shape_dirs}, shapedirs, f32)},
      {"posedirs", posedirs_npy},
      {"J_regressor", Floats({kJoints, nv}, regressor, f32)},
      {"weights", Floats({nv, kJoints}, weights, f32)},
      {"kintree_table", tree},
      {"f", SerializeNpy("<u4", {options.num_faces, 3}, faces.data(),
                         faces.size() * 4)},
      {"part2num", ObjectNpy()},
  };
}

std::string SyntheticNpz(
    const std::vector<std::pair<std::string, std::string>>& arrays,
    bool deflate) {
  if (!deflate) {
    // As SerializeNpz, which refuses the object arrays.
    std::vector<std::pair<std::string, std::string>> files;
    for (const auto& [name, npy] : arrays)
      files.emplace_back(name + ".npy", npy);
    return SerializeStoredZip(files).value();
  }
  std::string body, central;
  for (const auto& [name, npy] : arrays) {
    const std::string file = name + ".npy";
    const std::string data = RawDeflate(npy);
    std::string common;
    PutLe(&common, 20, 2);
    PutLe(&common, 0, 2);
    PutLe(&common, 8, 2);  // deflated
    PutLe(&common, 0, 2);
    PutLe(&common, 0x21, 2);
    PutLe(&common, ZipCrc32(npy), 4);
    PutLe(&common, data.size(), 4);
    PutLe(&common, npy.size(), 4);
    PutLe(&common, file.size(), 2);
    PutLe(&common, 0, 2);
    const uint64_t offset = body.size();
    PutLe(&body, 0x04034b50, 4);
    body += common + file + data;
    PutLe(&central, 0x02014b50, 4);
    PutLe(&central, 20, 2);
    central += common;
    PutLe(&central, 0, 6);  // comment, disk, internal attributes
    PutLe(&central, 0, 4);  // external attributes
    PutLe(&central, offset, 4);
    central += file;
  }
  std::string out = body + central;
  PutLe(&out, 0x06054b50, 4);
  PutLe(&out, 0, 4);
  PutLe(&out, arrays.size(), 2);
  PutLe(&out, arrays.size(), 2);
  PutLe(&out, central.size(), 4);
  PutLe(&out, body.size(), 4);
  PutLe(&out, 0, 2);
  return out;
}

std::string SyntheticSmplxModelNpz(uint32_t seed,
                                   const SyntheticModelOptions& options) {
  return SyntheticNpz(SyntheticSmplxArrays(seed, options), options.deflate);
}

}  // namespace mugl::testing
