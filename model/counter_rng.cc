#include "model/counter_rng.h"

#include <algorithm>

#include "model/fast_normal.h"

namespace mugl {
namespace {

constexpr uint32_t kMul0 = 0xD2511F53u;
constexpr uint32_t kMul1 = 0xCD9E8D57u;
constexpr uint32_t kWeyl0 = 0x9E3779B9u;
constexpr uint32_t kWeyl1 = 0xBB67AE85u;

inline void MulHiLo(uint32_t a, uint32_t b, uint32_t* hi, uint32_t* lo) {
  const uint64_t product = static_cast<uint64_t>(a) * b;
  *hi = static_cast<uint32_t>(product >> 32);
  *lo = static_cast<uint32_t>(product);
}

}  // namespace

std::array<uint32_t, 4> Philox4x32(std::array<uint32_t, 2> key,
                                   std::array<uint32_t, 4> ctr) {
  for (int round = 0; round < 10; ++round) {
    uint32_t hi0, lo0, hi1, lo1;
    MulHiLo(kMul0, ctr[0], &hi0, &lo0);
    MulHiLo(kMul1, ctr[2], &hi1, &lo1);
    ctr = {hi1 ^ ctr[1] ^ key[0], lo1, hi0 ^ ctr[3] ^ key[1], lo0};
    key[0] += kWeyl0;
    key[1] += kWeyl1;
  }
  return ctr;
}

CounterRng::CounterRng(uint64_t seed, uint64_t index)
    : key_{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32)},
      index_(index) {}

uint32_t CounterRng::NextUint32() {
  if (used_ == 4) {
    buffer_ = Philox4x32(
        key_,
        {static_cast<uint32_t>(index_), static_cast<uint32_t>(index_ >> 32),
         static_cast<uint32_t>(block_), static_cast<uint32_t>(block_ >> 32)});
    ++block_;
    used_ = 0;
  }
  return buffer_[used_++];
}

uint32_t CounterRng::UniformInt(uint32_t n) {
  // Lemire's nearly divisionless method with rejection: exact uniformity.
  uint64_t m = static_cast<uint64_t>(NextUint32()) * n;
  uint32_t low = static_cast<uint32_t>(m);
  if (low < n) {
    const uint32_t threshold = static_cast<uint32_t>(-n) % n;
    while (low < threshold) {
      m = static_cast<uint64_t>(NextUint32()) * n;
      low = static_cast<uint32_t>(m);
    }
  }
  return static_cast<uint32_t>(m >> 32);
}

double CounterRng::UniformOpen() {
  // 53 random bits, shifted by half a step so 0 and 1 never occur.
  const uint64_t hi = NextUint32() >> 5;  // 27 bits
  const uint64_t lo = NextUint32() >> 6;  // 26 bits
  const uint64_t bits = (hi << 26) | lo;
  return (static_cast<double>(bits) + 0.5) * (1.0 / 9007199254740992.0);
}

double CounterRng::Normal() {
  double value;
  Normals(1, &value);
  return value;
}

void CounterRng::Normals(int n, double* out) {
  int done = 0;
  if (n > 0 && has_spare_normal_) {
    has_spare_normal_ = false;
    out[done++] = spare_normal_;
  }
  // Each pair draws u1 then u2, as one Normal() call after another would.
  constexpr int kChunk = 64;
  double u1[kChunk], u2[kChunk], pairs_out[2 * kChunk];
  while (done < n) {
    const int pairs = std::min(kChunk, (n - done + 1) / 2);
    for (int i = 0; i < pairs; ++i) {
      u1[i] = UniformOpen();
      u2[i] = UniformOpen();
    }
    BoxMullerBatch(u1, u2, pairs, pairs_out);
    const int take = std::min(2 * pairs, n - done);
    std::copy_n(pairs_out, take, out + done);
    done += take;
    if (take < 2 * pairs) {  // n was odd: keep the last sine for later
      spare_normal_ = pairs_out[2 * pairs - 1];
      has_spare_normal_ = true;
    }
  }
}

}  // namespace mugl
