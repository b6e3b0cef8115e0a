// libFuzzer target: the emulator's AT command parser on arbitrary datagrams, and the typed reads
// of every command it accepts.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "colibri/ardrone/at_commands.hpp"
#include "colibri/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view d(reinterpret_cast<const char*>(data), size);
  const auto r = colibri::ardrone::parse_at(d);
  for (const auto& c : r.commands) {
    try {
      if (c.name == "PCMD" || c.name == "PCMD_MAG") (void)colibri::ardrone::read_pcmd(c);
      for (std::size_t i = 0; i < c.args.size(); ++i) (void)c.int_arg(i);
    } catch (const colibri::InputError&) {
    }
  }
  return 0;
}
