// Seeded random sources: one generator per noise source, derived from one master seed.
#pragma once

#include <cstdint>
#include <random>

namespace colibri::sim {

/// The simulator's noise sources; each gets its own generator so that changing one (say, more
/// packet loss) leaves every other sequence unchanged (common random numbers).
enum class Source : std::uint64_t {
  kNavdataNoise = 1,
  kNavdataLoss = 2,
  kWind = 3,
  kCameraFix = 4,
  kCameraImage = 5,
  kExcitation = 6,
};

/// SplitMix64 finalizer: a well-mixed 64-bit seed for `source` from the master seed.
constexpr std::uint64_t derive_seed(std::uint64_t master, Source source) {
  std::uint64_t z = master + 0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(source) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// A generator with the few draws the simulator needs. libstdc++'s distributions are
/// deterministic for a given seed, which is what byte-identical logs rely on.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : eng_(seed) {}
  double normal() { return normal_(eng_); }
  double uniform() { return uniform_(eng_); }  ///< in [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform_(eng_); }
  bool bernoulli(double p) { return p > 0.0 && uniform_(eng_) < p; }
  std::uint64_t bits() { return eng_(); }

 private:
  std::mt19937_64 eng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

}  // namespace colibri::sim
