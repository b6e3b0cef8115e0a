// libFuzzer target: a MATLAB file (colibri import FILE.mat --map), read through matio under a map
// that names a vector, a struct's field and a matrix's column (those of fuzz/mat_seed.cpp's
// file). Bad input is one InputError; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "colibri/core/error.hpp"
#include "colibri/importers/table.hpp"
#include "input_file.hpp"

namespace {

const char* const kMap = R"map(schema: colibri-map/1
time: {column: t}
columns:
  vx: {column: "pose(:,1)"}
  vy: {column: "pose(2,:)"}
  z: {column: lab.height}
  roll: {constant: 0}
  pitch: {constant: 0}
  yaw: {column: "pose(:,3)"}
)map";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string map_path = colibri::fuzz::as_file(reinterpret_cast<const std::uint8_t*>(kMap), std::string(kMap).size(), ".map.yaml");
  const std::string mat_path = colibri::fuzz::as_file(data, size, ".mat");
  try {
    using namespace colibri::importers;
    const TableMap map = read_map(map_path, TableMap::Role::kLog);
    (void)to_log(apply_map(read_mat(mat_path, map), map));
  } catch (const colibri::InputError&) {
  }
  return 0;
}
