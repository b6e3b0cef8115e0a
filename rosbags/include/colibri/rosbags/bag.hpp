// ROS 1 bags recorded with ardrone_autonomy into flight log v1 (docs/formats.md, "ROS bags").
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "colibri/core/flight_log.hpp"

namespace colibri::rosbags {

struct BagOptions {
  std::string navdata_topic = "/ardrone/navdata";  ///< ardrone_autonomy/Navdata
  std::string cmd_topic = "/cmd_vel";              ///< geometry_msgs/Twist, ardrone_autonomy's signs
};

struct BagImport {
  FlightLog log;
  std::vector<std::string> notes;  ///< one line each: topics, counts, the clocks
};

/// Reads the bag: a row per navdata message, on the drone's clock (its `tm`, microseconds since
/// boot) when it runs, else on the messages' stamps; the command in force at each row is the last
/// /cmd_vel received before it, put on the drone's clock by the navdata's own offset. Throws
/// InputError naming the file and the topic or message: an unreadable or truncated bag, a topic
/// missing or holding another message type, a message shorter than its definition.
BagImport import_bag(const std::filesystem::path& path, const BagOptions& o);

/// Whether a path names a ROS bag (.bag, any case).
bool is_bag_file(const std::filesystem::path& path);

}  // namespace colibri::rosbags
