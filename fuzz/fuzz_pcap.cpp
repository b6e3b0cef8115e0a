// libFuzzer target: the capture importer (libpcap) on arbitrary files, as `colibri import` reads them.
#include <cstddef>
#include <cstdint>

#include "colibri/capture/capture.hpp"
#include "colibri/core/error.hpp"
#include "input_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)colibri::capture::import_capture(colibri::fuzz::as_file(data, size, ".pcap"));
  } catch (const colibri::InputError&) {
  }
  return 0;
}
