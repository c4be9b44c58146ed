// Counter-based random numbers (Philox4x32-10) keyed by (seed, index), so that
// motion `index` of a request draws the same latent whatever else is in its
// batch, and in whatever order motions are made. Pure functions; thread-safe.
#ifndef MUGL_MODEL_COUNTER_RNG_H_
#define MUGL_MODEL_COUNTER_RNG_H_

#include <array>
#include <cstdint>

namespace mugl {

// One Philox4x32-10 block: 4 random 32-bit words for (key, counter).
std::array<uint32_t, 4> Philox4x32(std::array<uint32_t, 2> key,
                                   std::array<uint32_t, 4> counter);

// A stream of random numbers owned by one (seed, index) pair. Streams with
// different (seed, index) are independent; a stream is a pure function of
// them. Not synchronised (use one per thread).
class CounterRng {
 public:
  CounterRng(uint64_t seed, uint64_t index);

  uint32_t NextUint32();
  // Uniform integer in [0, n), n > 0, without modulo bias.
  uint32_t UniformInt(uint32_t n);
  // Uniform double in (0, 1): never 0, never 1.
  double UniformOpen();
  // Standard normal, by the Box-Muller transform (pairs are cached), with
  // fast_normal.h's log, sin and cos: the same bytes on every CPU.
  double Normal();
  // n standard normals: exactly the values of n successive Normal() calls
  // (and the same state after), computed many at a time.
  void Normals(int n, double* out);

 private:
  std::array<uint32_t, 2> key_;
  uint64_t block_ = 0;
  std::array<uint32_t, 4> buffer_{};
  int used_ = 4;
  bool has_spare_normal_ = false;
  double spare_normal_ = 0;
  uint64_t index_;
};

}  // namespace mugl

#endif  // MUGL_MODEL_COUNTER_RNG_H_
