// AR.Drone 2.0 AT commands (UDP port 5556): the text the drone's firmware parses, built from
// colibri's normalized commands. Byte layouts of the drone's protocol live in this folder only
// (docs/real-drone.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "colibri/core/types.hpp"

namespace colibri::ardrone {

/// A float argument as the drone reads it: the int32 with the same bits (-0.8f is -1085485875).
std::int32_t float_bits(float f);

/// AT*REF's argument: bits 18, 20, 22, 24 and 28 are always set (the documented base 0x11540000);
/// bit 9 asks to take off (clear: land), bit 8 toggles the emergency state.
inline constexpr std::uint32_t kRefBase = 0x11540000u;
inline constexpr std::uint32_t kRefTakeOff = 1u << 9;
inline constexpr std::uint32_t kRefEmergency = 1u << 8;

/// AT*PCMD's flag: bit 0 set means the progressive commands are used; clear, the drone hovers
/// (holds its position from the bottom camera) whatever the other arguments say.
inline constexpr int kPcmdProgressive = 1;

/// The drone's four set-points as fractions of its limits, each in [-1, 1], with the firmware's
/// signs (negative pitch: nose down, flies forward; negative roll: left side down; positive gaz:
/// climbs; negative yaw: turns left, counter-clockwise).
struct Pcmd {
  float roll = 0, pitch = 0, gaz = 0, yaw = 0;
};

/// colibri's normalized command [u_vx, u_vy, u_z, u_yaw] (docs/conventions.md) on the wire:
/// pitch = -u_vx, roll = -u_vy, gaz = u_z, yaw = -u_yaw, each clamped to [-1, 1]; and back.
Pcmd pcmd_from_command(const Vec4& u);
Vec4 command_from_pcmd(const Pcmd& p);

/// Builds AT commands with strictly increasing sequence numbers (the drone ignores a command whose
/// number is not above the last one it took; a new session starts at 1) and packs them into
/// datagrams of at most 1024 bytes.
class AtEncoder {
 public:
  explicit AtEncoder(std::uint32_t first_sequence = 1) : seq_(first_sequence) {}

  std::string ref(bool take_off, bool emergency = false);  ///< AT*REF
  std::string pcmd(const Pcmd& p, bool hover);             ///< AT*PCMD (hover: flag 0, zero arguments)
  /// AT*PCMD_MAG with the magnetometer heading psi and its accuracy, both fractions in [-1, 1].
  std::string pcmd_mag(const Pcmd& p, bool hover, float psi, float psi_accuracy);
  std::string ftrim();                                      ///< AT*FTRIM (flat trim, on the ground)
  std::string config(std::string_view key, std::string_view value);  ///< AT*CONFIG="key","value"
  /// AT*CONFIG_IDS (to precede every AT*CONFIG in multi-configuration mode).
  std::string config_ids(std::string_view session, std::string_view user, std::string_view application);
  std::string comwdg();                                     ///< AT*COMWDG (resets the link watchdog)
  std::string ctrl(int mode, int arg = 0);                  ///< AT*CTRL (5: acknowledge a config, 4: get the config)
  /// AT*COLIBRI_SYNC=seq,navseq: colibri's own command, for the emulator's lockstep mode only (a real
  /// drone ignores commands it does not know): everything sent in answer to navdata packet navseq
  /// has been sent, and the emulator may take its next step.
  std::string sync(std::uint32_t navdata_sequence);

  std::uint32_t next_sequence() const { return seq_; }

 private:
  std::uint32_t seq_;
  std::string make(std::string_view name, std::string_view args);
};

/// The drone's rule for AT sequence numbers: a command runs only when its number is above the last
/// one that ran, and 1 starts the count again (a client that connects, or reconnects).
class AtSequence {
 public:
  /// Whether a command numbered seq runs; if it does, it becomes the last.
  bool accept(std::uint32_t seq);

 private:
  std::optional<std::uint32_t> last_;
};

inline constexpr std::size_t kMaxAtDatagram = 1024;

/// One command as the drone's side reads it: AT*NAME=seq[,arg]... terminated by a carriage return;
/// quoted arguments are unquoted.
struct AtCommand {
  std::string name;  ///< REF, PCMD, PCMD_MAG, FTRIM, CONFIG, CONFIG_IDS, COMWDG, CTRL, ...
  std::uint32_t sequence = 0;
  std::vector<std::string> args;
  /// Argument i as an int32 / as the float whose bits it holds. Throw InputError naming the command.
  std::int32_t int_arg(std::size_t i) const;
  float float_arg(std::size_t i) const;
};

/// A datagram parsed: the well-formed commands in order, and one message per malformed one (the
/// drone skips those and goes on).
struct AtParse {
  std::vector<AtCommand> commands;
  std::vector<std::string> errors;
};
AtParse parse_at(std::string_view datagram);

/// A PCMD or PCMD_MAG command's set-points and whether it asks to hover (flag bit 0 clear). Throws
/// InputError when the command has too few arguments.
struct PcmdCommand {
  Pcmd p;
  bool hover = true;
};
PcmdCommand read_pcmd(const AtCommand& c);

/// Joins commands into as few datagrams as fit in kMaxAtDatagram bytes, in order. Throws
/// InputError for a single command longer than that.
std::vector<std::string> pack_datagrams(const std::vector<std::string>& commands);

}  // namespace colibri::ardrone
