// libFuzzer target: a parameter file as a person may have typed it. Bad input is one InputError;
// anything else (another exception, a crash, a sanitizer report) is a bug. What was read is
// written and read again: a file colibri writes, it must read.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "colibri/core/error.hpp"
#include "colibri/core/params.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = colibri::fuzz::as_file(data, size, ".yaml");
  std::optional<colibri::Params> p;
  try {
    p = colibri::read_params(path);
  } catch (const colibri::InputError&) {
    return 0;
  }
  colibri::write_params(path + ".out.yaml", *p);
  (void)colibri::read_params(path + ".out.yaml");
  return 0;
}
