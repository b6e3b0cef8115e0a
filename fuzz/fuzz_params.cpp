// libFuzzer target: a parameter file as a person may have typed it. Bad input is one InputError;
// anything else (another exception, a crash, a sanitizer report) is a bug. What was read is
// written and read again: a file colibri writes, it must read. The simulator's section, which core
// carries as YAML, is read too, as every command reads it.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "colibri/core/error.hpp"
#include "colibri/core/params.hpp"
#include "colibri/sim/params.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = colibri::fuzz::as_file(data, size, ".yaml");
  std::optional<colibri::Params> p;
  try {
    p = colibri::read_params(path);
    if (p->sim) (void)colibri::sim::sim_params(*p, "the fuzzer");
  } catch (const colibri::InputError&) {
    return 0;
  }
  colibri::write_params(path + ".out.yaml", *p);
  const colibri::Params q = colibri::read_params(path + ".out.yaml");
  if (q.sim) (void)colibri::sim::sim_params(q, "the fuzzer");
  return 0;
}
