// libFuzzer target: a ROS 1 bag (colibri import FILE.bag), read through rosbag_storage and
// decoded by the message definitions it stores. Bad input is one InputError; anything else
// (another exception, a crash, a leak) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "colibri/core/error.hpp"
#include "colibri/rosbags/bag.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = colibri::fuzz::as_file(data, size, ".bag");
  try {
    (void)colibri::rosbags::import_bag(path, colibri::rosbags::BagOptions{});
  } catch (const colibri::InputError&) {
  }
  return 0;
}
