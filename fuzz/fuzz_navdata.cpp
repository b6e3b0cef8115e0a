// libFuzzer target: the navdata decoder on arbitrary packets. The custom mutator repairs the
// checksum after each mutation, so that most inputs get past it into the option parsing (a random
// change would otherwise be rejected at the checksum, and the rest never exercised).
#include <cstddef>
#include <cstdint>
#include <span>

#include "colibri/ardrone/navdata.hpp"
#include "colibri/core/error.hpp"

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t max_size);

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t max_size, unsigned int) {
  const std::size_t n = LLVMFuzzerMutate(data, size, max_size);
  colibri::ardrone::fix_navdata_checksum(std::span<std::uint8_t>(data, n));
  return n;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto p = colibri::ardrone::decode_navdata(std::span<const std::uint8_t>(data, size));
    if (p.size > size) __builtin_trap();  // a packet never claims more than it was given
    (void)colibri::ardrone::navdata_json(p);
    if (p.demo) (void)colibri::ardrone::to_nav_sample(*p.demo, 0.0);
  } catch (const colibri::InputError&) {
    // rejected with a message: what bad packets must get
  }
  return 0;
}
