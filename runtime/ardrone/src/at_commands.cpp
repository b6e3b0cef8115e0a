// AT command text (at_commands.hpp).
#include "colibri/ardrone/at_commands.hpp"

#include <algorithm>
#include <bit>
#include <string>

#include "colibri/core/error.hpp"

namespace colibri::ardrone {

std::int32_t float_bits(float f) { return std::bit_cast<std::int32_t>(f); }

namespace {
float clamp1(double v) { return static_cast<float>(std::clamp(v, -1.0, 1.0)); }

std::string quoted(std::string_view s) {
  if (s.find('"') != std::string_view::npos || s.find('\r') != std::string_view::npos)
    throw InputError("AT*CONFIG: a key or value may not contain '\"' or a carriage return: " + std::string(s));
  std::string q(1, '"');  // appended, not "lit" + string: GCC 12's -Wrestrict misfires on the latter
  q.append(s);
  q.push_back('"');
  return q;
}

std::string pcmd_args(const Pcmd& p, bool hover) {
  if (hover) return "0,0,0,0,0";
  return std::to_string(kPcmdProgressive) + "," + std::to_string(float_bits(p.roll)) + "," + std::to_string(float_bits(p.pitch)) +
         "," + std::to_string(float_bits(p.gaz)) + "," + std::to_string(float_bits(p.yaw));
}
}  // namespace

Pcmd pcmd_from_command(const Vec4& u) { return {clamp1(-u(1)), clamp1(-u(0)), clamp1(u(2)), clamp1(-u(3))}; }

Vec4 command_from_pcmd(const Pcmd& p) {
  return Vec4(-static_cast<double>(p.pitch), -static_cast<double>(p.roll), static_cast<double>(p.gaz), -static_cast<double>(p.yaw));
}

std::string AtEncoder::make(std::string_view name, std::string_view args) {
  std::string s = "AT*";
  s += name;
  s += '=';
  s += std::to_string(seq_++);
  if (!args.empty()) {
    s += ',';
    s += args;
  }
  s += '\r';
  return s;
}

std::string AtEncoder::ref(bool take_off, bool emergency) {
  const std::uint32_t v = kRefBase | (take_off ? kRefTakeOff : 0u) | (emergency ? kRefEmergency : 0u);
  return make("REF", std::to_string(v));
}

std::string AtEncoder::pcmd(const Pcmd& p, bool hover) { return make("PCMD", pcmd_args(p, hover)); }

std::string AtEncoder::pcmd_mag(const Pcmd& p, bool hover, float psi, float psi_accuracy) {
  return make("PCMD_MAG", pcmd_args(p, hover) + "," + std::to_string(float_bits(psi)) + "," + std::to_string(float_bits(psi_accuracy)));
}

std::string AtEncoder::ftrim() { return make("FTRIM", ""); }

std::string AtEncoder::config(std::string_view key, std::string_view value) { return make("CONFIG", quoted(key) + "," + quoted(value)); }

std::string AtEncoder::config_ids(std::string_view session, std::string_view user, std::string_view application) {
  return make("CONFIG_IDS", quoted(session) + "," + quoted(user) + "," + quoted(application));
}

std::string AtEncoder::comwdg() { return make("COMWDG", ""); }

std::string AtEncoder::ctrl(int mode, int arg) { return make("CTRL", std::to_string(mode) + "," + std::to_string(arg)); }

std::vector<std::string> pack_datagrams(const std::vector<std::string>& commands) {
  std::vector<std::string> out;
  for (const std::string& c : commands) {
    if (c.size() > kMaxAtDatagram)
      throw InputError("AT command of " + std::to_string(c.size()) + " bytes exceeds the " + std::to_string(kMaxAtDatagram) +
                       "-byte datagram: " + c.substr(0, 40));
    if (out.empty() || out.back().size() + c.size() > kMaxAtDatagram) out.emplace_back();
    out.back() += c;
  }
  return out;
}

}  // namespace colibri::ardrone
