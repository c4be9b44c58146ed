// The CPU features the fast path's kernels are chosen by at run time (the
// vector kernels are compiled with target attributes, never with -mavx2, so
// one binary runs on any x86-64 CPU). Header-only; any code in model/ may
// call these. Thread-safe: each answer is computed once.
#ifndef MUGL_MODEL_CPU_FEATURES_H_
#define MUGL_MODEL_CPU_FEATURES_H_

namespace mugl {

// Whether the CPU has AVX2 (and, for the second, FMA too). False on other
// architectures.
inline bool CpuHasAvx2() {
#if defined(__x86_64__) || defined(__i386__)
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

inline bool CpuHasAvx2Fma() {
#if defined(__x86_64__) || defined(__i386__)
  static const bool has =
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
#else
  return false;
#endif
}

}  // namespace mugl

#endif  // MUGL_MODEL_CPU_FEATURES_H_
