// ROS 1 bags through rosbag_storage. The messages are decoded by the definition each bag stores
// with its connection: ardrone_autonomy's Navdata grew fields over its releases, and Debian ships
// no ardrone_autonomy message package, so the layout is read from the bag rather than compiled in
// (only the fields used are looked up by name). Hand-rolled for that reason: ROS 1's C++ has no
// run-time message introspection in Debian.
#include "colibri/rosbags/bag.hpp"

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "colibri/core/angles.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri::rosbags {
namespace {

// A field of a message definition.
struct Field {
  std::string type;  // primitive, "time", "duration", "string" or "Header"
  std::string name;
  int array = 0;     // 0: a scalar; -1: variable length; n > 0: fixed length
};

std::size_t primitive_size(const std::string& t) {
  static const std::map<std::string, std::size_t> sizes = {
      {"bool", 1},    {"int8", 1},    {"uint8", 1},   {"byte", 1},    {"char", 1},     {"int16", 2},    {"uint16", 2},
      {"int32", 4},   {"uint32", 4},  {"int64", 8},   {"uint64", 8},  {"float32", 4},  {"float64", 8},  {"time", 8},
      {"duration", 8}};
  const auto it = sizes.find(t);
  return it == sizes.end() ? 0 : it->second;
}

// The top-level fields of a definition (the text before its first "===" line: the nested types'
// definitions follow it). Constants ("int32 X=1") are not fields.
std::vector<Field> parse_definition(const std::string& text, const std::string& where) {
  std::vector<Field> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("===", 0) == 0) break;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream ls(line);
    std::string type, name;
    if (!(ls >> type >> name)) continue;
    if (name.find('=') != std::string::npos || line.find('=') != std::string::npos) continue;
    Field f;
    f.name = name;
    if (const auto open = type.find('['); open != std::string::npos) {
      const std::string n = type.substr(open + 1, type.size() - open - 2);
      f.array = n.empty() ? -1 : std::max(1, std::atoi(n.c_str()));
      type.erase(open);
    }
    if (type == "std_msgs/Header") type = "Header";
    if (type != "Header" && type != "string" && primitive_size(type) == 0)
      throw InputError(where + ": field '" + name + "' is of type " + type + ", which this reader does not decode");
    f.type = type;
    out.push_back(f);
  }
  return out;
}

// One message's bytes, decoded by its definition into the numbers of its scalar fields (the
// header's seq and stamp as header.seq and header.stamp, s).
class Decoder {
 public:
  Decoder(const std::vector<std::uint8_t>& b, std::string where) : b_(b), where_(std::move(where)) {}
  std::map<std::string, double> decode(const std::vector<Field>& fields) {
    std::map<std::string, double> v;
    for (const Field& f : fields) {
      if (f.type == "Header") {
        v["header.seq"] = static_cast<double>(take<std::uint32_t>());
        v["header.stamp"] = time();
        skip(take<std::uint32_t>());  // frame_id
        continue;
      }
      if (f.array != 0) {
        const std::size_t n = f.array > 0 ? static_cast<std::size_t>(f.array) : take<std::uint32_t>();
        for (std::size_t i = 0; i < n; ++i) element(f.type);
        continue;
      }
      v[f.name] = element(f.type);
    }
    return v;
  }

 private:
  template <class T>
  T take() {
    if (at_ + sizeof(T) > b_.size()) throw InputError(where_ + ": the message ends before its definition does");
    T x;
    std::memcpy(&x, b_.data() + at_, sizeof(T));  // ROS 1 serializes little-endian
    at_ += sizeof(T);
    return x;
  }
  void skip(std::size_t n) {
    if (n > b_.size() - at_) throw InputError(where_ + ": the message ends before its definition does");
    at_ += n;
  }
  double time() {
    const auto sec = take<std::uint32_t>();
    const auto nsec = take<std::uint32_t>();
    return static_cast<double>(sec) + 1e-9 * static_cast<double>(nsec);
  }
  double element(const std::string& t) {
    if (t == "string") {
      skip(take<std::uint32_t>());
      return 0.0;
    }
    if (t == "time" || t == "duration") return time();
    if (t == "float32") return static_cast<double>(take<float>());
    if (t == "float64") return take<double>();
    if (t == "int8") return take<std::int8_t>();
    if (t == "uint8" || t == "byte" || t == "char" || t == "bool") return take<std::uint8_t>();
    if (t == "int16") return take<std::int16_t>();
    if (t == "uint16") return take<std::uint16_t>();
    if (t == "int32") return take<std::int32_t>();
    if (t == "uint32") return take<std::uint32_t>();
    if (t == "int64") return static_cast<double>(take<std::int64_t>());
    return static_cast<double>(take<std::uint64_t>());
  }
  const std::vector<std::uint8_t>& b_;
  std::string where_;
  std::size_t at_ = 0;
};

// ardrone_autonomy's state numbers.
std::string state_name(double s) {
  switch (static_cast<int>(s)) {
    case 1: return "init";
    case 2: return "landed";
    case 3:
    case 7: return "flying";
    case 4: return "hovering";
    case 6: return "taking-off";
    case 8: return "landing";
    default: return "other";
  }
}

double need(const std::map<std::string, double>& v, const char* name, const std::string& where) {
  const auto it = v.find(name);
  if (it == v.end()) throw InputError(where + ": its definition has no field '" + name + "'");
  return it->second;
}

struct NavMessage {
  double stamp = 0.0, bag_t = 0.0;  // s, host clock
  double tm = 0.0;                  // us, drone clock (0 when absent)
  LogRow row;
};

// rosbag_storage sizes its buffers by the lengths a bag's records declare and does not check
// that the allocation succeeded: a damaged header asking for 4 GB is a crash where memory is
// limited. So the record stream of a version 2.0 bag (docs/formats.md) is walked first, every
// length held to what the file holds and a chunk's uncompressed size to kMaxChunkBytes.
constexpr std::uint32_t kMaxChunkBytes = 256u << 20;

// What to do about a bag that ends early, said wherever one is found.
constexpr const char* kCutShort = " (cut short? rosbag reindex repairs a bag whose recording stopped)";

void check_records(const std::string& file) {
  const std::string cut = kCutShort;
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file + ": cannot read the file");
  const std::string magic = "#ROSBAG V2.0\n";
  std::string head(magic.size(), '\0');
  if (!in.read(head.data(), static_cast<std::streamsize>(head.size())) || head != magic)
    throw InputError(file + ": not a ROS bag of version 2.0 (it does not begin with #ROSBAG V2.0)");
  in.seekg(0, std::ios::end);
  const auto end = static_cast<std::uint64_t>(in.tellg());
  std::uint64_t at = magic.size();
  auto u32 = [&](std::uint64_t pos) {
    std::uint32_t v = 0;
    in.seekg(static_cast<std::streamoff>(pos));
    in.read(reinterpret_cast<char*>(&v), 4);
    return v;
  };
  for (std::size_t record = 1; at < end; ++record) {
    const std::string where = file + ": record " + std::to_string(record) + " at byte " + std::to_string(at);
    if (end - at < 8) throw InputError(where + ": the file ends inside it" + cut);
    const std::uint32_t header_len = u32(at);
    if (header_len > end - at - 8)
      throw InputError(where + ": its header claims " + std::to_string(header_len) + " bytes, past the file's end" + cut);
    // The header's fields (length, name=value): a chunk's op is 0x05, its uncompressed size `size`.
    std::string header(header_len, '\0');
    in.seekg(static_cast<std::streamoff>(at + 4));
    in.read(header.data(), header_len);
    bool chunk = false;
    std::optional<std::uint32_t> size;
    for (std::size_t f = 0; f + 4 <= header.size();) {
      std::uint32_t len = 0;
      std::memcpy(&len, header.data() + f, 4);
      if (len > header.size() - f - 4) throw InputError(where + ": a header field runs past its header");
      const std::string field = header.substr(f + 4, len);
      if (field == std::string("op=\x05", 4)) chunk = true;
      if (field.rfind("size=", 0) == 0 && field.size() == 9) {
        std::uint32_t v = 0;
        std::memcpy(&v, field.data() + 5, 4);
        size = v;
      }
      f += 4 + len;
    }
    if (chunk && size && *size > kMaxChunkBytes)
      throw InputError(where + ": a chunk of " + std::to_string(*size) + " bytes uncompressed, over " + std::to_string(kMaxChunkBytes));
    const std::uint64_t data_at = at + 4 + header_len;
    if (end - data_at < 4) throw InputError(where + ": the file ends inside it" + cut);
    const std::uint32_t data_len = u32(data_at);
    if (data_len > end - data_at - 4)
      throw InputError(where + ": its data claim " + std::to_string(data_len) + " bytes, past the file's end" + cut);
    at = data_at + 4 + data_len;
  }
}

}  // namespace

bool is_bag_file(const std::filesystem::path& path) { return has_extension(path, ".bag"); }

BagImport import_bag(const std::filesystem::path& path, const BagOptions& o) {
  const std::string file = path.string();
  if (o.navdata_topic == o.cmd_topic) throw InputError("import: --navdata-topic and --cmd-topic both name " + o.cmd_topic);
  std::vector<NavMessage> nav;
  std::vector<std::pair<double, Vec4>> cmds;  // host time, colibri's command
  std::size_t index = 0;
  check_records(file);
  try {
    rosbag::Bag bag;
    bag.open(file, rosbag::bagmode::Read);
    rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{o.navdata_topic, o.cmd_topic}));
    std::optional<std::vector<Field>> nav_fields;
    std::vector<std::uint8_t> buf;
    for (const rosbag::MessageInstance& m : view) {
      ++index;
      const std::string where = file + ": " + m.getTopic() + ", message " + std::to_string(index);
      buf.resize(m.size());
      ros::serialization::OStream s(buf.data(), static_cast<std::uint32_t>(buf.size()));
      m.write(s);
      if (m.getTopic() == o.navdata_topic) {
        if (m.getDataType() != "ardrone_autonomy/Navdata")
          throw InputError(file + ": topic " + o.navdata_topic + " holds " + m.getDataType() + ", not ardrone_autonomy/Navdata (--navdata-topic)");
        if (!nav_fields) nav_fields = parse_definition(m.getMessageDefinition(), file + ": " + o.navdata_topic);
        const auto v = Decoder(buf, where).decode(*nav_fields);
        NavMessage n;
        n.bag_t = m.getTime().toSec();
        n.stamp = v.count("header.stamp") ? v.at("header.stamp") : n.bag_t;
        n.tm = v.count("tm") ? v.at("tm") : 0.0;
        constexpr double deg = std::numbers::pi / 180.0;
        // ardrone_autonomy's signs are colibri's (docs/conventions.md): rotX, rotY, rotZ are the
        // firmware's phi, -theta, -psi and vy its -vy; altd is mm, vx, vy mm/s.
        LogRow& r = n.row;
        r.nav.vx_b = 1e-3 * need(v, "vx", where);
        r.nav.vy_b = 1e-3 * need(v, "vy", where);
        r.nav.z = 1e-3 * need(v, "altd", where);
        r.nav.roll = deg * need(v, "rotX", where);
        r.nav.pitch = deg * need(v, "rotY", where);
        r.nav.yaw = wrap_angle(deg * need(v, "rotZ", where));
        r.has_link = true;
        r.seq = v.count("header.seq") ? static_cast<std::uint32_t>(v.at("header.seq")) : static_cast<std::uint32_t>(nav.size());
        r.state = v.count("state") ? state_name(v.at("state")) : "other";
        nav.push_back(std::move(n));
      } else {
        if (m.getDataType() != "geometry_msgs/Twist")
          throw InputError(file + ": topic " + o.cmd_topic + " holds " + m.getDataType() + ", not geometry_msgs/Twist (--cmd-topic)");
        static const std::vector<Field> twist = {{"float64", "lx", 0}, {"float64", "ly", 0}, {"float64", "lz", 0},
                                                 {"float64", "ax", 0}, {"float64", "ay", 0}, {"float64", "az", 0}};
        const auto v = Decoder(buf, where).decode(twist);
        // ardrone_autonomy sends roll -linear.y, pitch -linear.x, gaz linear.z, yaw -angular.z;
        // colibri's u is minus roll and pitch and yaw (docs/conventions.md), so the Twist's own.
        Vec4 u(v.at("lx"), v.at("ly"), v.at("lz"), v.at("az"));
        cmds.emplace_back(m.getTime().toSec(), u.cwiseMax(-1.0).cwiseMin(1.0));
      }
    }
  } catch (const rosbag::BagException& e) {
    throw InputError(file + ": cannot read the bag" + (index ? " after message " + std::to_string(index) : std::string()) + ": " + e.what() +
                     kCutShort);
  } catch (const ros::Exception& e) {
    throw InputError(file + ": cannot read the bag" + (index ? " after message " + std::to_string(index) : std::string()) + ": " + e.what());
  }
  if (nav.empty()) throw InputError(file + ": no message on " + o.navdata_topic + " (--navdata-topic)");
  std::sort(nav.begin(), nav.end(), [](const NavMessage& a, const NavMessage& b) { return a.bag_t < b.bag_t; });
  // The drone's clock when its tm runs (every step forward), else the messages' stamps.
  bool drone_clock = nav.size() > 1;
  for (std::size_t i = 1; i < nav.size() && drone_clock; ++i) drone_clock = nav[i].tm > nav[i - 1].tm;
  // Host to drone: the navdata arrive late by at least the link's shortest latency, so the
  // largest tm - stamp is the clocks' offset less it.
  double offset = 0.0;  // s, drone clock less host clock
  if (drone_clock) {
    offset = std::numeric_limits<double>::lowest();
    for (const NavMessage& n : nav) offset = std::max(offset, 1e-6 * n.tm - n.stamp);
  }
  const double t0 = drone_clock ? 1e-6 * nav.front().tm : nav.front().stamp;
  BagImport out;
  out.log.source = file;
  out.log.groups.link = true;
  std::sort(cmds.begin(), cmds.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::size_t next = 0;
  std::optional<Vec4> u;
  double last_t = std::numeric_limits<double>::lowest();
  std::size_t dropped = 0;
  for (NavMessage& n : nav) {
    LogRow r = std::move(n.row);
    r.t = (drone_clock ? 1e-6 * n.tm : n.stamp) - t0;
    r.t_rx = n.bag_t - nav.front().bag_t;
    if (!(r.t > last_t)) {
      ++dropped;  // a stamp that does not move on
      continue;
    }
    while (next < cmds.size() && cmds[next].first + offset - t0 <= r.t) u = cmds[next++].second;
    r.has_u = u.has_value();
    r.u = u.value_or(Vec4::Zero());
    last_t = r.t;
    out.log.rows.push_back(std::move(r));
  }
  out.notes.push_back(std::to_string(nav.size()) + " messages on " + o.navdata_topic + ", " + std::to_string(cmds.size()) + " on " +
                      o.cmd_topic);
  out.notes.push_back(drone_clock ? "times on the drone's clock (tm); commands moved onto it by the navdata's offset"
                                  : "times from the messages' stamps (tm does not run): the host's clock, with the link's jitter");
  if (dropped) out.notes.push_back(std::to_string(dropped) + " navdata messages left out: their time does not move on");
  return out;
}

}  // namespace colibri::rosbags
