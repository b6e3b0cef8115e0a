// The live view (docs/view.md): a page on the ground station showing the camera with the mark, the
// top view, the axes' strips and the drone's state, fed by a Feed; served with cpp-httplib, the
// live data as server-sent events and the camera as an MJPEG stream.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "colibri/core/types.hpp"
#include "colibri/view/feed.hpp"

namespace colibri::view {

/// What the page shows that does not change during the flight.
struct ViewInfo {
  std::string title;               ///< "simulate circle", "fly eight", "view flight.csv"
  std::string source;              ///< simulate, fly, emulate or view
  std::vector<Vec4> path;          ///< the mission's reference [x, y, z, yaw] every 0.1 s (world frame)
  std::optional<std::pair<Vec3, Vec3>> box;  ///< m, the --box limits (min, max)
  std::vector<Vec3> mark_w;        ///< m, the mark's points, world frame
  double max_position_std = 0.5;   ///< m, the safety's hover limit
  double max_fixless_s = 3.0;      ///< s without a fix before the safety hovers
  double link_silence_s = 0.0;     ///< s of navdata silence the link lands at (0: no link)
  bool truth = false;              ///< the rows carry the truth
  bool camera = true;              ///< images are to come
};

/// The buttons of `fly`: each goes through the same path as Ctrl-C or a failsafe. Empty: not offered
/// (their requests are answered 404).
struct ViewControls {
  std::function<void()> land, emergency;
};

struct ViewOptions {
  std::string host = "127.0.0.1";
  int port = 8080;              ///< 0: any free port (port() tells)
  std::filesystem::path web_dir;  ///< the page's files; empty: the build tree's (default_web_dir)
  double history_s = 20.0;      ///< s of strips a page that opens gets at once
  double batch_s = 0.04;        ///< s between two updates of the page
  int write_timeout_s = 2;      ///< a browser that stops reading this long is disconnected
};

/// Where the build put the page and its npm dependencies.
std::filesystem::path default_web_dir();

struct ViewStats {
  std::uint64_t batches = 0;      ///< updates made
  std::uint64_t frames = 0;       ///< camera images encoded
  std::uint64_t rows = 0;         ///< rows read from the feed
  std::size_t history_bytes = 0;  ///< held for pages that open: bounded by history_s
  int clients = 0;                ///< event and camera streams open now
};

class ViewServer {
 public:
  /// Binds and starts serving. Throws InputError naming the address when the port cannot be had
  /// (in use) and when a page file is missing.
  ViewServer(const ViewOptions& o, ViewInfo info, Feed& feed, ViewControls controls = {});
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;
  int port() const;
  std::string url() const;  ///< http://host:port/
  ViewStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace colibri::view
