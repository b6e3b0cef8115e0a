// Seeded random sources: one generator per noise source, derived from one master seed.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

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
  kGroundCamera = 7,  ///< the emulator's camera while the drone stands landed
  kAir = 8,           ///< the disturbances inside the firmware's loops
};

/// SplitMix64 finalizer: a well-mixed 64-bit seed for `source` from the master seed.
constexpr std::uint64_t derive_seed(std::uint64_t master, Source source) {
  std::uint64_t z = master + 0x9E3779B97F4A7C15ull * (static_cast<std::uint64_t>(source) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// The draws one generator made, in order: what normal() and uniform() returned (uniform() as its
/// [0, 1) draw) and bits() (as its bit pattern), and which of the three each was.
struct DrawTape {
  enum class Kind : std::uint8_t { kNormal, kUniform, kBits };
  std::vector<double> values;
  std::vector<Kind> kinds;
};

/// Every generator's draws in one simulated flight of one master seed. The simulator's draws do
/// not depend on the vehicle's state (every sensor draws a fixed count per sample, seen or not,
/// delivered or not), so a flight of the same seed under other commands makes the same draws in
/// the same order: gain tuning flies every candidate on the same seeds, and replaying a recording
/// saves it drawing (about a tenth of a geometric flight's time) with the same numbers.
struct NoiseRecording {
  std::uint64_t seed = 0;  ///< the master seed it was recorded with
  bool complete = false;   ///< set by whoever recorded it once the flight is over; then read-only
  std::array<DrawTape, static_cast<std::size_t>(Source::kAir) + 1> by_source;  ///< indexed by Source
};

/// A generator with the few draws the simulator needs. libstdc++'s distributions are
/// deterministic for a given seed, which is what byte-identical logs rely on.
///
/// It can also record its draws into a DrawTape, or replay a tape a generator of the same seed
/// recorded: the replay returns the recorded numbers and, past the tape's end, goes on as that
/// generator would have (it regenerates the tape's draws once to get there). A replay asked for
/// another kind of draw than was recorded at that place throws std::logic_error: its owner's draws
/// depended on something the recording's did not, and the numbers would silently differ.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : seed_(seed), eng_(seed) {}
  /// Records every draw into *tape, which must outlive the generator.
  static Rng recording(std::uint64_t seed, DrawTape* tape) {
    Rng r(seed);
    r.record_ = tape;
    return r;
  }
  /// Replays *tape (recorded with `seed`; it must outlive the generator).
  static Rng replaying(std::uint64_t seed, const DrawTape* tape) {
    Rng r(seed);
    r.replay_ = tape;
    return r;
  }

  double normal() {
    if (replay_) return replayed(DrawTape::Kind::kNormal);
    return kept(normal_(eng_), DrawTape::Kind::kNormal);
  }
  /// In [0, 1).
  double uniform() {
    if (replay_) return replayed(DrawTape::Kind::kUniform);
    return kept(uniform_(eng_), DrawTape::Kind::kUniform);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  bool bernoulli(double p) { return p > 0.0 && uniform() < p; }
  std::uint64_t bits() {
    if (replay_) return std::bit_cast<std::uint64_t>(replayed(DrawTape::Kind::kBits));
    const std::uint64_t b = eng_();
    kept(std::bit_cast<double>(b), DrawTape::Kind::kBits);
    return b;
  }

 private:
  double kept(double v, DrawTape::Kind kind) {
    if (record_) {
      record_->values.push_back(v);
      record_->kinds.push_back(kind);
    }
    return v;
  }
  double replayed(DrawTape::Kind kind) {
    if (next_ < replay_->values.size() && replay_->kinds[next_] == kind) return replay_->values[next_++];
    return replayed_slowly(kind);
  }
  // A draw of the wrong kind (throws) or past the tape's end.
  double replayed_slowly(DrawTape::Kind kind);

  std::uint64_t seed_;
  std::mt19937_64 eng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  DrawTape* record_ = nullptr;
  const DrawTape* replay_ = nullptr;
  std::size_t next_ = 0;  // the replay's place in *replay_
};

}  // namespace colibri::sim
