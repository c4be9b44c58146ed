#include "motion/export/joint_names.h"

#include <iterator>
#include <string>
#include <vector>

#include "motion/kinematics.h"

namespace mugl {

const std::vector<std::string>& MuglJointNames() {
  static const std::vector<std::string>* const kNames =
      new std::vector<std::string>(std::begin(kMuglJointNames),
                                   std::end(kMuglJointNames));
  return *kNames;
}

}  // namespace mugl
