// Replay of recorded draws (random.hpp).
#include "colibri/sim/random.hpp"

#include <stdexcept>
#include <string>

namespace colibri::sim {

double Rng::replayed_slowly(DrawTape::Kind kind) {
  if (next_ < replay_->values.size()) {
    if (replay_->kinds[next_] != kind)
      throw std::logic_error("random draws replayed out of order: draw " + std::to_string(next_) +
                             " was recorded as another kind");
    return replay_->values[next_++];
  }
  // Past the tape: regenerate its draws once, so that the engine and the normal distribution's
  // spare value are where the recording generator's were, and go on drawing.
  const DrawTape* tape = replay_;
  replay_ = nullptr;
  for (DrawTape::Kind k : tape->kinds) {
    switch (k) {
      case DrawTape::Kind::kNormal: normal_(eng_); break;
      case DrawTape::Kind::kUniform: uniform_(eng_); break;
      case DrawTape::Kind::kBits: eng_(); break;
    }
  }
  switch (kind) {
    case DrawTape::Kind::kNormal: return normal();
    case DrawTape::Kind::kUniform: return uniform();
    case DrawTape::Kind::kBits: break;
  }
  return std::bit_cast<double>(bits());
}

}  // namespace colibri::sim
