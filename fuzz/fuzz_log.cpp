// libFuzzer target: a flight log (docs/formats.md) as any program may have written it.
#include <cstddef>
#include <cstdint>

#include "colibri/core/error.hpp"
#include "colibri/core/flight_log.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)colibri::read_log(colibri::fuzz::as_file(data, size, ".csv"));
  } catch (const colibri::InputError&) {
  }
  return 0;
}
