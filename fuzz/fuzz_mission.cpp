// libFuzzer target: a mission file (docs/missions.md), read and then sampled over its length.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "colibri/core/error.hpp"
#include "colibri/missions/mission.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto m = colibri::missions::load(colibri::fuzz::as_file(data, size, ".yaml"));
    const double d = std::min(m->duration(), 1e4);
    for (int i = 0; i <= 100; ++i) (void)m->at(d * i / 100.0);
    (void)m->pushes();
    (void)m->corners();
  } catch (const colibri::InputError&) {
  }
  return 0;
}
