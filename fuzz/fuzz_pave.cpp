// libFuzzer target: PaVE reassembly on an arbitrary stream, fed in pieces whose sizes come from the
// input itself (a TCP stream arrives cut anywhere). Every byte must end up in a frame, skipped, or
// pending.
#include <cstddef>
#include <cstdint>
#include <span>

#include "colibri/ardrone/pave.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 97;
  const std::span<const std::uint8_t> s(data + 1, size - 1);
  colibri::ardrone::PaveParser p;
  std::size_t in_frames = 0;
  for (std::size_t at = 0; at < s.size(); at += piece) {
    p.feed(s.subspan(at, std::min(piece, s.size() - at)));
    while (auto f = p.next()) in_frames += f->header_size + f->payload.size();
  }
  if (in_frames + p.stats().skipped_bytes + p.pending() != s.size()) __builtin_trap();
  return 0;
}
