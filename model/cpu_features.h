// The vector instructions the fast path's kernels use, chosen at run time by
// the CPU (the kernels are compiled with target attributes, never with
// -mavx2 or -march=native, so one binary runs on any x86-64 CPU). Every
// kernel computes each element by the same operations whatever the lane
// width, so the three choices give the same bytes; the limit below lets
// tests and benchmarks run the narrower kernels on a wider CPU.
//
// Header-only; any code in model/ may call these. Thread-safe: the CPU's
// answer is computed once, the limit is an atomic.
#ifndef MUGL_MODEL_CPU_FEATURES_H_
#define MUGL_MODEL_CPU_FEATURES_H_

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace mugl {

// Ordered: each includes what the ones before it need.
enum class VectorIsa : int {
  kScalar = 0,   // std::fma and scalar code
  kAvx2Fma = 1,  // 8 lanes
  kAvx512 = 2,   // 16 lanes (AVX-512F)
};

inline const char* VectorIsaName(VectorIsa isa) {
  switch (isa) {
    case VectorIsa::kAvx512:
      return "avx512";
    case VectorIsa::kAvx2Fma:
      return "avx2";
    case VectorIsa::kScalar:
      break;
  }
  return "scalar";
}

// The widest the CPU has.
inline VectorIsa CpuVectorIsa() {
#if defined(__x86_64__) || defined(__i386__)
  static const VectorIsa isa = [] {
    if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
      return VectorIsa::kScalar;
    }
    return __builtin_cpu_supports("avx512f") ? VectorIsa::kAvx512
                                             : VectorIsa::kAvx2Fma;
  }();
  return isa;
#else
  return VectorIsa::kScalar;
#endif
}

// Every kernel choice this CPU can run, the scalar one first (tests and
// benchmarks comparing them).
inline std::vector<VectorIsa> CpuVectorIsas() {
  std::vector<VectorIsa> isas;
  for (int isa = 0; isa <= static_cast<int>(CpuVectorIsa()); ++isa) {
    isas.push_back(static_cast<VectorIsa>(isa));
  }
  return isas;
}

namespace cpu_features_internal {
// The widest the kernels may use: MUGL_VECTOR_ISA (scalar, avx2 or avx512)
// when set, else no limit.
inline std::atomic<int>& Limit() {
  static std::atomic<int> limit([] {
    const char* env = std::getenv("MUGL_VECTOR_ISA");
    if (env && std::strcmp(env, "scalar") == 0) {
      return static_cast<int>(VectorIsa::kScalar);
    }
    if (env && std::strcmp(env, "avx2") == 0) {
      return static_cast<int>(VectorIsa::kAvx2Fma);
    }
    return static_cast<int>(VectorIsa::kAvx512);
  }());
  return limit;
}
}  // namespace cpu_features_internal

// What the kernels use: the CPU's widest within the limit.
inline VectorIsa ActiveVectorIsa() {
  const int limit =
      cpu_features_internal::Limit().load(std::memory_order_relaxed);
  const int cpu = static_cast<int>(CpuVectorIsa());
  return static_cast<VectorIsa>(cpu < limit ? cpu : limit);
}

// Caps the kernels at `isa` for the whole process while it lives, then puts
// back the limit it found (tests comparing the kernels; calls already
// running finish as they started). Not for concurrent use by several
// threads.
class ScopedVectorIsaLimit {
 public:
  explicit ScopedVectorIsaLimit(VectorIsa isa)
      : previous_(cpu_features_internal::Limit().exchange(
            static_cast<int>(isa), std::memory_order_relaxed)) {}
  ~ScopedVectorIsaLimit() {
    cpu_features_internal::Limit().store(previous_, std::memory_order_relaxed);
  }
  ScopedVectorIsaLimit(const ScopedVectorIsaLimit&) = delete;
  ScopedVectorIsaLimit& operator=(const ScopedVectorIsaLimit&) = delete;

 private:
  const int previous_;
};

}  // namespace mugl

#endif  // MUGL_MODEL_CPU_FEATURES_H_
