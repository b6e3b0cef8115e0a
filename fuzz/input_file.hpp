// What the file-reading targets share: the fuzzer's bytes as a file, since what people type and
// load reaches colibri as a path (the readers take paths, and name them in their errors).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

namespace colibri::fuzz {

/// Writes the bytes to this process's file with the given extension and returns its path.
inline std::string as_file(const std::uint8_t* data, std::size_t size, const std::string& ext) {
  const std::string path = "/tmp/colibri_fuzz_" + std::to_string(::getpid()) + ext;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace colibri::fuzz
