// Portable random numbers for sweeps and the plant's noise (PLANT.md 3-5). std:: distributions are implementation-defined (libstdc++
// and libc++ give different normals from the same engine, and libstdc++ has changed its own), so
// a sweep that must give the same numbers on every machine uses a generator and transforms that
// are written out here: SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number
// generators", OOPSLA 2014; the constants of Vigna's reference splitmix64.c), 53-bit uniforms,
// and Box-Muller for normals. The only libm calls are log, sqrt and cos of the Box-Muller
// transform; sqrt is exact in IEEE 754, log and cos are glibc's (faithfully rounded, the same on
// every x86-64 and aarch64 glibc since 2.28).
#pragma once

#include <cmath>
#include <cstdint>

namespace auvtune::engine {

inline constexpr uint64_t kSplitMixGamma = 0x9E3779B97F4A7C15ull;

// The SplitMix64 output function (a bijection of 64-bit words).
constexpr uint64_t splitmix64_mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Output k (0-based) of SplitMix64 seeded with `seed`, in O(1): the generator's state after k+1
// steps is seed + (k+1) gamma. This is how a run's seed comes from the sweep's seed and the run's
// index, and a parameter's stream from the run's seed and the parameter's position, so any run
// can be drawn alone, in any order, on any machine.
constexpr uint64_t splitmix64_at(uint64_t seed, uint64_t k) {
  return splitmix64_mix(seed + (k + 1) * kSplitMixGamma);
}

class SplitMix64 {
 public:
  explicit constexpr SplitMix64(uint64_t seed) : state_(seed) {}
  constexpr uint64_t next() {
    state_ += kSplitMixGamma;
    return splitmix64_mix(state_);
  }
  // Uniform in [0, 1) on the 2^53 grid: the top 53 bits, exactly representable.
  constexpr double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Standard normal by Box-Muller, cos branch; always takes two outputs (the sine mate is dropped
  // so that every draw consumes the same amount of the stream). 1 - u is in (0, 1], so the log is
  // finite.
  double normal() {
    const double u1 = 1.0 - uniform01();
    const double u2 = uniform01();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  uint64_t state_;
};

// Standard normals for the plant's noise (PLANT.md 3-5), where draws are many (a few per physics
// step) and each stream has one consumer: Box-Muller keeping both outputs, the cosine one first
// and the sine one at the next call. Half the libm work of SplitMix64::normal per draw; the
// sequence is fixed by the seed and the number of draws, as PLANT.md asks.
class GaussianStream {
 public:
  explicit GaussianStream(uint64_t seed) : rng_(seed) {}
  double next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - rng_.uniform01();
    const double u2 = rng_.uniform01();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * M_PI * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  SplitMix64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace auvtune::engine
