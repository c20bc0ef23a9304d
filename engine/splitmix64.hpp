// Portable random numbers for sweeps and the plant's noise (PLANT.md 3-5). std:: distributions are implementation-defined (libstdc++
// and libc++ give different normals from the same engine, and libstdc++ has changed its own), so
// a sweep that must give the same numbers on every machine uses a generator and transforms that
// are written out here: SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number
// generators", OOPSLA 2014; the constants of Vigna's reference splitmix64.c), 53-bit uniforms,
// Box-Muller for the sweeps' normals and a ziggurat for the plant's. The only libm calls are log,
// sqrt, cos and exp; sqrt is exact in IEEE 754, the others are glibc's (faithfully rounded, the
// same on every x86-64 and aarch64 glibc since 2.28).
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

// The layers of a 128-layer ziggurat for the standard normal (Marsaglia and Tsang, "The
// ziggurat method for generating random variables", J. Stat. Softw. 5(8), 2000, in Doornik's
// ZIGNOR form, "An improved ziggurat method to generate normal random samples", 2005): x[0] is
// the base strip's pseudo-width V / f(R), x[1] = R, x[i] the right edge of strip i, x[128] = 0;
// ratio[i] = x[i+1] / x[i]. Built once from exp, log and sqrt (glibc's, as above).
struct ZigguratTable {
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;           // start of the tail
  static constexpr double kV = 9.91256303526217e-3;       // area of each layer
  double x[kLayers + 1];
  double ratio[kLayers];
  ZigguratTable() {
    const double f = std::exp(-0.5 * kR * kR);
    x[0] = kV / f;
    x[1] = kR;
    for (int i = 2; i < kLayers; ++i)
      x[i] = std::sqrt(-2.0 * std::log(kV / x[i - 1] + std::exp(-0.5 * x[i - 1] * x[i - 1])));
    x[kLayers] = 0.0;
    for (int i = 0; i < kLayers; ++i) ratio[i] = x[i + 1] / x[i];
  }
  static const ZigguratTable& get() {
    static const ZigguratTable table;
    return table;
  }
};

// Standard normals for the plant's noise (PLANT.md 3-5), where draws are many (a few per physics
// step) and each stream has one consumer: the ziggurat above, exact (not an approximation: the
// strips' rejection tests make the output N(0, 1) to double precision). One SplitMix64 output
// usually makes one normal (its top 53 bits the uniform, its low 7 bits the strip), accepted
// 98.8 % of the time with a multiply and a compare; Box-Muller needed a log and a sine or
// cosine per two normals, three quarters of the plant run's noise cost (issue 17). The sequence
// is fixed by the seed and the number of draws, as PLANT.md asks (how many outputs a draw takes
// depends only on the stream).
class GaussianStream {
 public:
  explicit GaussianStream(uint64_t seed) : rng_(seed), z_(&ZigguratTable::get()) {}
  double next() {
    for (;;) {
      const uint64_t r = rng_.next();
      const int i = static_cast<int>(r & (ZigguratTable::kLayers - 1));
      // Uniform in [-1, 1) on the 2^-52 grid from the top 53 bits.
      const double u = static_cast<double>(r >> 11) * 0x1.0p-52 - 1.0;
      if (std::abs(u) < z_->ratio[i]) return u * z_->x[i];  // inside the strip's rectangle
      if (i == 0) return tail(u < 0.0);
      // The wedge between the rectangle and the density: accept under f.
      const double xx = u * z_->x[i];
      const double f0 = std::exp(-0.5 * (z_->x[i] * z_->x[i] - xx * xx));
      const double f1 = std::exp(-0.5 * (z_->x[i + 1] * z_->x[i + 1] - xx * xx));
      if (f1 + rng_.uniform01() * (f0 - f1) < 1.0) return xx;
    }
  }

 private:
  // Marsaglia's tail beyond R: 1 - u is in (0, 1], so the logs are finite.
  double tail(bool negative) {
    const double R = ZigguratTable::kR;
    double x, y;
    do {
      x = std::log(1.0 - rng_.uniform01()) / R;  // <= 0
      y = std::log(1.0 - rng_.uniform01());
    } while (-2.0 * y < x * x);
    return negative ? x - R : R - x;
  }

  SplitMix64 rng_;
  const ZigguratTable* z_;
};

}  // namespace auvtune::engine
