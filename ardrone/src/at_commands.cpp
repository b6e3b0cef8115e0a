// AT command text (at_commands.hpp).
#include "colibri/ardrone/at_commands.hpp"

#include <algorithm>
#include <bit>
#include <climits>
#include <cstdint>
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

std::string AtEncoder::sync(std::uint32_t navdata_sequence) { return make("COLIBRI_SYNC", std::to_string(navdata_sequence)); }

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

namespace {

// One command's text between "AT*" and its '\r'.
AtCommand parse_one(std::string_view c) {
  const std::size_t eq = c.find('=');
  if (eq == std::string_view::npos || eq == 0) throw InputError("no '=' after the name");
  AtCommand out;
  out.name = std::string(c.substr(0, eq));
  for (char ch : out.name)
    if (!((ch >= 'A' && ch <= 'Z') || ch == '_')) throw InputError("bad character in the name " + out.name);
  std::vector<std::string> fields;
  std::string cur;
  bool quoted_field = false, in_quotes = false;
  for (std::size_t i = eq + 1; i < c.size(); ++i) {
    const char ch = c[i];
    if (in_quotes) {
      if (ch == '"') in_quotes = false;
      else cur += ch;
    } else if (ch == '"') {
      if (!cur.empty() || quoted_field) throw InputError("a quote inside an argument");
      in_quotes = quoted_field = true;
    } else if (ch == ',') {
      fields.push_back(cur);
      cur.clear();
      quoted_field = false;
    } else {
      if (quoted_field) throw InputError("text after a quoted argument");
      cur += ch;
    }
  }
  if (in_quotes) throw InputError("unterminated quote");
  fields.push_back(cur);
  const std::string& seq = fields.front();
  if (seq.empty() || seq.size() > 10 || seq.find_first_not_of("0123456789") != std::string::npos)
    throw InputError("sequence number '" + seq + "' is not a number");
  const unsigned long long v = std::stoull(seq);
  if (v > 0xFFFFFFFFull) throw InputError("sequence number " + seq + " out of range");
  out.sequence = static_cast<std::uint32_t>(v);
  out.args.assign(fields.begin() + 1, fields.end());
  return out;
}

}  // namespace

std::int32_t AtCommand::int_arg(std::size_t i) const {
  if (i >= args.size()) throw InputError("AT*" + name + ": argument " + std::to_string(i + 1) + " missing");
  const std::string& a = args[i];
  const bool neg = !a.empty() && a[0] == '-';
  const std::string digits = neg ? a.substr(1) : a;
  if (digits.empty() || digits.size() > 10 || digits.find_first_not_of("0123456789") != std::string::npos)
    throw InputError("AT*" + name + ": argument " + std::to_string(i + 1) + " '" + a + "' is not an integer");
  const long long v = neg ? -std::stoll(digits) : std::stoll(digits);
  if (v < INT32_MIN || v > INT32_MAX) throw InputError("AT*" + name + ": argument " + std::to_string(i + 1) + " out of range");
  return static_cast<std::int32_t>(v);
}

float AtCommand::float_arg(std::size_t i) const { return std::bit_cast<float>(int_arg(i)); }

AtParse parse_at(std::string_view d) {
  AtParse out;
  std::size_t at = 0;
  while (at < d.size()) {
    const std::size_t start = d.find("AT*", at);
    if (start == std::string_view::npos) {
      out.errors.push_back("byte " + std::to_string(at) + ": " + std::to_string(d.size() - at) + " bytes that are not a command");
      break;
    }
    if (start != at) out.errors.push_back("byte " + std::to_string(at) + ": " + std::to_string(start - at) + " bytes before AT*");
    const std::size_t end = d.find('\r', start);
    if (end == std::string_view::npos) {
      out.errors.push_back("byte " + std::to_string(start) + ": command without its carriage return");
      break;
    }
    try {
      out.commands.push_back(parse_one(d.substr(start + 3, end - start - 3)));
    } catch (const InputError& e) {
      out.errors.push_back("byte " + std::to_string(start) + ": " + e.what());
    }
    at = end + 1;
  }
  return out;
}

PcmdCommand read_pcmd(const AtCommand& c) {
  PcmdCommand out;
  const int flag = c.int_arg(0);
  out.p = {c.float_arg(1), c.float_arg(2), c.float_arg(3), c.float_arg(4)};
  out.hover = (flag & kPcmdProgressive) == 0;
  return out;
}

bool AtSequence::accept(std::uint32_t seq) {
  if (seq != 1 && last_ && seq <= *last_) return false;
  last_ = seq;
  return true;
}

}  // namespace colibri::ardrone
