// `--view [PORT]` on the commands that fly, and `colibri view`: the live view's page for one command.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <optional>
#include <string>

#include "colibri/core/params.hpp"
#include "colibri/flight/safety.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/view/feed.hpp"
#include "colibri/view/server.hpp"

namespace colibri::apps {

struct ViewFlags {
  std::optional<int> port;          ///< none: no view
  std::string host = "127.0.0.1";
  double linger_s = -1.0;           ///< s the page stays up after the flight; < 0: until Ctrl-C
};
/// --view [PORT], --view-host HOST and --view-linger S on c.
void add_view_options(CLI::App* c, ViewFlags& f);

/// The page's fixed part for mission m flown for duration_s with p's marker and safety limits.
view::ViewInfo mission_view_info(const std::string& title, const std::string& source, const Params& p, const missions::Mission& m,
                                 double duration_s, const std::optional<flight::Box>& box, bool truth, bool camera);

/// A view for this command: its feed, and the server (started at once; InputError, exit 2, when
/// the port cannot be had). Nothing when the flags ask for none.
class ViewSession {
 public:
  ViewSession(const ViewFlags& f, view::ViewInfo info, view::ViewControls controls = {});
  bool on() const { return server_ != nullptr; }
  view::Feed* feed() { return on() ? &feed_ : nullptr; }
  /// After the flight: keeps the page up for linger_s, or until an interrupt (Ctrl-C).
  void linger();

 private:
  ViewFlags f_;
  view::Feed feed_;
  std::unique_ptr<view::ViewServer> server_;
};

}  // namespace colibri::apps
