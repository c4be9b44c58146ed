// A small BVH reader for the exporter tests, written from the BVH format's
// description and sharing no code with motion/export: it parses HIERARCHY
// and MOTION, then computes every joint's world position per frame by the
// format's own rule (world = parent world * translate(OFFSET + position
// channels) * the rotation channels applied in the order listed).
// Test-only; pure functions.
#ifndef MUGL_TESTS_MOTION_EXPORT_BVH_TEST_READER_H_
#define MUGL_TESTS_MOTION_EXPORT_BVH_TEST_READER_H_

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "tests/motion/export/fk_reference.h"

namespace mugl::testing {

struct BvhJoint {
  std::string name;  // "" for an end site
  int parent = -1;
  Vec3 offset{};
  std::vector<std::string> channels;
};

struct BvhFile {
  std::vector<BvhJoint> joints;  // file order, end sites included
  int num_roots = 0;
  int num_frames = 0;
  double frame_time = 0;
  std::vector<std::vector<double>> frames;  // channel values per frame
};

class BvhTestReader {
 public:
  // Parses `text`; on failure returns false and sets *error.
  static bool Parse(const std::string& text, BvhFile* file,
                    std::string* error) {
    BvhTestReader reader(text);
    return reader.ParseAll(file, error);
  }

  // World positions [frame][joint] (file order, end sites included).
  static std::vector<std::vector<Vec3>> WorldPositions(const BvhFile& file) {
    std::vector<std::vector<Vec3>> out;
    for (const std::vector<double>& values : file.frames) {
      std::vector<Mat3> rotation(file.joints.size());
      std::vector<Vec3> position(file.joints.size());
      size_t next = 0;
      for (size_t j = 0; j < file.joints.size(); ++j) {
        const BvhJoint& joint = file.joints[j];
        Vec3 local = joint.offset;
        Mat3 r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        for (const std::string& channel : joint.channels) {
          const double v = values[next++];
          const int axis = channel[0] - 'X';
          if (channel.substr(1) == "position") {
            local[axis] += v;
          } else {
            r = MatMul(r, AxisRotation(axis, v));
          }
        }
        if (joint.parent < 0) {
          rotation[j] = r;
          position[j] = local;
        } else {
          const Vec3 moved = MatVec(rotation[joint.parent], local);
          for (int k = 0; k < 3; ++k) {
            position[j][k] = position[joint.parent][k] + moved[k];
          }
          rotation[j] = MatMul(rotation[joint.parent], r);
        }
      }
      out.push_back(position);
    }
    return out;
  }

 private:
  explicit BvhTestReader(const std::string& text) : in_(text) {}

  static Mat3 AxisRotation(int axis, double degrees) {
    const double a = degrees * M_PI / 180, c = std::cos(a), s = std::sin(a);
    switch (axis) {
      case 0:
        return {1, 0, 0, 0, c, -s, 0, s, c};
      case 1:
        return {c, 0, s, 0, 1, 0, -s, 0, c};
      default:
        return {c, -s, 0, s, c, 0, 0, 0, 1};
    }
  }

  bool Next(std::string* token) { return static_cast<bool>(in_ >> *token); }

  bool Expect(const std::string& want) {
    std::string token;
    if (Next(&token) && token == want) return true;
    error_ = "expected '" + want + "', got '" + token + "'";
    return false;
  }

  bool Number(double* v) {
    std::string token;
    if (!Next(&token)) {
      error_ = "number expected at end of file";
      return false;
    }
    char* end = nullptr;
    *v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(*v)) {
      error_ = "bad number '" + token + "'";
      return false;
    }
    return true;
  }

  // After "ROOT name", "JOINT name" or "End Site": the braced body.
  bool ParseJoint(const std::string& name, int parent, BvhFile* file) {
    const int self = static_cast<int>(file->joints.size());
    file->joints.push_back({name, parent, {}, {}});
    if (!Expect("{") || !Expect("OFFSET")) return false;
    for (int k = 0; k < 3; ++k) {
      if (!Number(&file->joints[self].offset[k])) return false;
    }
    std::string token;
    while (Next(&token)) {
      if (token == "}") return true;
      if (token == "CHANNELS") {
        double n;
        if (!Number(&n)) return false;
        for (int i = 0; i < static_cast<int>(n); ++i) {
          std::string channel;
          if (!Next(&channel)) return false;
          if (channel.size() < 2 || channel[0] < 'X' || channel[0] > 'Z' ||
              (channel.substr(1) != "position" &&
               channel.substr(1) != "rotation")) {
            error_ = "bad channel " + channel;
            return false;
          }
          file->joints[self].channels.push_back(channel);
        }
      } else if (token == "JOINT") {
        std::string child;
        if (!Next(&child) || !ParseJoint(child, self, file)) return false;
      } else if (token == "End") {
        if (!Expect("Site") || !ParseJoint("", self, file)) return false;
      } else {
        error_ = "unexpected '" + token + "' in joint " + name;
        return false;
      }
    }
    error_ = "end of file inside joint " + name;
    return false;
  }

  bool ParseAll(BvhFile* file, std::string* error) {
    const bool ok = ParseAllInner(file);
    if (!ok) *error = error_;
    return ok;
  }

  bool ParseAllInner(BvhFile* file) {
    if (!Expect("HIERARCHY")) return false;
    std::string token;
    while (Next(&token) && token == "ROOT") {
      std::string name;
      if (!Next(&name) || !ParseJoint(name, -1, file)) return false;
      ++file->num_roots;
    }
    if (token != "MOTION") {
      error_ = "expected MOTION, got '" + token + "'";
      return false;
    }
    double frames;
    if (!Expect("Frames:") || !Number(&frames) || !Expect("Frame") ||
        !Expect("Time:") || !Number(&file->frame_time)) {
      return false;
    }
    file->num_frames = static_cast<int>(frames);
    size_t channels = 0;
    for (const BvhJoint& joint : file->joints) {
      channels += joint.channels.size();
    }
    for (int t = 0; t < file->num_frames; ++t) {
      std::vector<double> values(channels);
      for (double& v : values) {
        if (!Number(&v)) return false;
      }
      file->frames.push_back(std::move(values));
    }
    if (Next(&token)) {
      error_ = "trailing data '" + token + "'";
      return false;
    }
    return true;
  }

  std::istringstream in_;
  std::string error_;
};

}  // namespace mugl::testing

#endif  // MUGL_TESTS_MOTION_EXPORT_BVH_TEST_READER_H_
