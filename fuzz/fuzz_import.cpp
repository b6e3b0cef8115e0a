// libFuzzer target: another tool's CSV table under a column map (colibri import --map). The input
// is "MAP\n%%\nTABLE", or a table alone under the shipped pulse-test map. Bad input is one
// InputError; anything else is a bug. What was imported is written and read again: a log colibri
// writes, it must read.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <optional>
#include <string>

#include "colibri/core/error.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/importers/table.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const std::size_t cut = in.find("\n%%\n");
  std::string map_path = COLIBRI_PULSE_MAP;
  std::string table = in;
  if (cut != std::string::npos) {
    map_path = colibri::fuzz::as_file(data, cut + 1, ".map.yaml");
    table = in.substr(cut + 4);
  }
  const std::string table_path =
      colibri::fuzz::as_file(reinterpret_cast<const std::uint8_t*>(table.data()), table.size(), ".csv");
  std::optional<colibri::FlightLog> log;
  try {
    using namespace colibri::importers;
    log = to_log(apply_map(read_table(table_path), read_map(map_path, TableMap::Role::kLog)));
  } catch (const colibri::InputError&) {
    return 0;
  }
  colibri::write_log(table_path + ".out.csv", *log);
  (void)colibri::read_log(table_path + ".out.csv");
  return 0;
}
