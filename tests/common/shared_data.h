// Where tests find the published weights and reference vectors: the
// MUGL_OFFICIAL_DIR environment variable, else ../shared/mugl-official beside
// the project (compiled in as MUGL_SHARED_DIR). Tests call
// MUGL_SKIP_WITHOUT_SHARED() so that the suite passes without them.
#ifndef MUGL_TESTS_COMMON_SHARED_DATA_H_
#define MUGL_TESTS_COMMON_SHARED_DATA_H_

#include <sys/stat.h>

#include <cstdlib>
#include <string>

namespace mugl::testing {

inline std::string SharedDir() {
  const char* env = std::getenv("MUGL_OFFICIAL_DIR");
  if (env != nullptr && *env != '\0') return env;
#ifdef MUGL_SHARED_DIR
  return MUGL_SHARED_DIR;
#else
  return "../shared/mugl-official";
#endif
}

inline std::string SharedFile(const std::string& name) {
  return SharedDir() + "/" + name;
}

inline bool HaveSharedFile(const std::string& name) {
  struct stat info;
  return stat(SharedFile(name).c_str(), &info) == 0;
}

}  // namespace mugl::testing

#define MUGL_SKIP_WITHOUT_SHARED(file)                                     \
  do {                                                                     \
    if (!::mugl::testing::HaveSharedFile(file)) {                          \
      GTEST_SKIP() << "needs " << ::mugl::testing::SharedFile(file)        \
                   << " (set MUGL_OFFICIAL_DIR or place ../shared beside " \
                      "the project)";                                      \
    }                                                                      \
  } while (0)

#endif  // MUGL_TESTS_COMMON_SHARED_DATA_H_
