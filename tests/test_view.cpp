// The live view (docs/view.md): what it serves and refuses, that a page that stops reading costs
// the flight nothing, and that a lockstep flight watched logs what it logs unwatched.
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "colibri/core/error.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/emulator/emulator.hpp"
#include "colibri/flight/ardrone_link.hpp"
#include "colibri/flight/runtime.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/view/feed.hpp"
#include "colibri/view/server.hpp"
#include "emulator_helpers.hpp"
#include "test_helpers.hpp"

// After Eigen: <resolv.h>, which cpp-httplib includes, defines _res, a name Eigen uses.
#include <httplib.h>

namespace colibri::view {
namespace {

using colibri::testing::Drone;
using colibri::testing::LockstepLink;
using colibri::testing::lockstep_drone;

ViewInfo info() {
  ViewInfo v;
  v.title = "test";
  v.source = "simulate";
  v.path = {Vec4(0, 1, 1.2, 0), Vec4(1, 0, 1.2, 0)};
  v.mark_w = {Vec3(2.5, 0.15, 1.1)};
  return v;
}

ViewOptions any_port() {
  ViewOptions o;
  o.port = 0;
  return o;
}

LogRow row_at(double t) {
  LogRow r;
  r.t = t;
  r.u = Vec4(0.1, -0.2, 0.3, -0.4);
  r.nav.z = 1.2;
  r.has_est = true;
  r.est << 0.1 * t, 1.0 - t, 1.2, 0.01 * t, 0, 0, 0, 0;
  r.has_ref = true;
  r.ref = Vec4(0.1 * t + 0.01, 1.0 - t, 1.2, 0.0);
  return r;
}

// AddressSanitizer keeps freed memory in quarantine: resident memory then says nothing of leaks.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif

// Resident memory, kB (Linux).
long rss_kb() {
  std::ifstream in("/proc/self/status");
  std::string key;
  long v = 0;
  while (in >> key) {
    if (key == "VmRSS:") {
      in >> v;
      return v;
    }
    in.ignore(1 << 20, '\n');
  }
  return -1;
}

// A browser that asks for a stream and then never reads: a TCP socket with a small receive buffer.
class StuckClient {
 public:
  StuckClient(int port, const std::string& path) : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    int small = 4096;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) throw std::runtime_error("connect");
    const std::string req = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    if (::send(fd_, req.data(), req.size(), 0) != static_cast<ssize_t>(req.size())) throw std::runtime_error("send");
  }
  ~StuckClient() { ::close(fd_); }

 private:
  int fd_;
};

// Waits (up to 20 s of wall time) for pred; its value then.
template <class P>
bool eventually(P pred) {
  for (int i = 0; i < 400 && !pred(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return pred();
}

TEST(View, AnswersThePagesOwnRequestsAndNothingElse) {
  // GIVEN a view with the buttons of `fly`
  Feed feed;
  int lands = 0, emergencies = 0;
  ViewServer server(any_port(), info(), feed, ViewControls{[&] { ++lands; }, [&] { ++emergencies; }});
  httplib::Client c("127.0.0.1", server.port());
  // THEN the page, its script and its plotting library are served, from the build tree ...
  for (const char* p : {"/", "/view.js", "/view.css", "/uPlot.iife.min.js", "/uPlot.min.css", "/info"}) {
    auto r = c.Get(p);
    ASSERT_TRUE(r) << p;
    EXPECT_EQ(r->status, 200) << p;
    EXPECT_GT(r->body.size(), 100u) << p;
  }
  EXPECT_NE(c.Get("/")->body.find("uPlot.iife.min.js"), std::string::npos);
  const auto j = nlohmann::json::parse(c.Get("/info")->body);
  EXPECT_EQ(j["title"], "test");
  EXPECT_EQ(j["controls"], true);
  EXPECT_EQ(j["path"].size(), 2u);
  // ... no image before the first one came
  EXPECT_EQ(c.Get("/frame.jpg")->status, 404);
  // ... and anything else, by any method, is 404: no file of the directory but the page's
  for (const char* p : {"/nothing", "/package.json", "/../CMakeLists.txt", "/index.html/..", "/land", "/emergency"})
    EXPECT_EQ(c.Get(p)->status, 404) << p;
  EXPECT_EQ(c.Post("/", "", "text/plain")->status, 404);
  EXPECT_EQ(c.Put("/land", "", "text/plain")->status, 404);
  EXPECT_EQ(c.Delete("/info")->status, 404);
  EXPECT_EQ(lands, 0);
  // AND the buttons call what they were given, once a request
  EXPECT_EQ(c.Post("/land", "", "text/plain")->status, 200);
  EXPECT_EQ(c.Post("/emergency", "", "text/plain")->status, 200);
  EXPECT_EQ(lands, 1);
  EXPECT_EQ(emergencies, 1);
}

TEST(View, WithoutButtonsTheirRequestsAre404) {
  Feed feed;
  ViewServer server(any_port(), info(), feed);
  httplib::Client c("127.0.0.1", server.port());
  EXPECT_EQ(c.Post("/land", "", "text/plain")->status, 404);
  EXPECT_EQ(c.Post("/emergency", "", "text/plain")->status, 404);
  EXPECT_EQ(nlohmann::json::parse(c.Get("/info")->body)["controls"], false);
}

TEST(View, APortInUseIsRefusedNamingIt) {
  Feed a, b;
  ViewServer first(any_port(), info(), a);
  ViewOptions o;
  o.port = first.port();
  try {
    ViewServer second(o, info(), b);
    FAIL() << "a second server on port " << o.port;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(o.port)), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
}

TEST(View, TheCommandsRefuseAPortInUseAndAMalformedLogWithExit2) {
  colibri::testing::TempDir dir;
  Feed feed;
  ViewServer taken(any_port(), info(), feed);
  const std::string port = std::to_string(taken.port());
  // GIVEN a port another program listens on: each command that flies refuses it before flying
  for (const std::string& cmd : {"simulate circle --geometric --duration 2 --out " + (dir / "c.csv").string() + " --view " + port,
                                "fly hover --lockstep --port-base 1 --params " + std::string(COLIBRI_SOURCE_DIR) +
                                    "/datasets/ardrone_model.yaml --out " + (dir / "f.csv").string() + " --view " + port}) {
    const auto r = colibri::testing::run_colibri(cmd, dir.path());
    EXPECT_EQ(r.status, 2) << cmd << "\n" << r.err;
    EXPECT_NE(r.err.find("127.0.0.1:" + port), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "c.csv"));
  }
  // AND a view opened wider than this machine says so
  const auto wide = colibri::testing::run_colibri("simulate hover --geometric --duration 1 --out " + (dir / "h.csv").string() +
                                                  " --view 0 --view-host 0.0.0.0 --view-linger 0", dir.path());
  EXPECT_EQ(wide.status, 0) << wide.err;
  EXPECT_NE(wide.err.find("warning: listening on 0.0.0.0, not 127.0.0.1 only: anyone who can reach it sees the flight"), std::string::npos)
      << wide.err;
  // AND `colibri view` of a malformed log exits 2 naming the file, line and column, as `log check` does
  colibri::testing::write_text(dir / "bad.csv", "t,u_vx,u_vy,u_z,u_yaw,vx,vy,z,roll,pitch,yaw\n0,0,0,0,0,0,0,1,0,0,0\n0.005,0,0,0,0,abc,0,1,0,0,0\n");
  const auto v = colibri::testing::run_colibri("view " + (dir / "bad.csv").string() + " --port 0 --linger 0", dir.path());
  const auto c = colibri::testing::run_colibri("log check " + (dir / "bad.csv").string(), dir.path());
  EXPECT_EQ(v.status, 2);
  EXPECT_EQ(c.status, 2);
  EXPECT_NE(v.err.find("bad.csv:3:"), std::string::npos) << v.err;
  EXPECT_NE(v.err.find("'vx'"), std::string::npos) << v.err;
  EXPECT_EQ(v.err.find("view: http"), std::string::npos) << "served a malformed log: " << v.err;
  // AND a video that is not a PaVE capture, and a speed out of range, exit 2 naming them
  ASSERT_EQ(colibri::testing::run_colibri("simulate hover --geometric --duration 1 --out " + (dir / "ok.csv").string(), dir.path()).status, 0);
  colibri::testing::write_text(dir / "noise.bin", std::string(5000, 'x'));
  const auto vid = colibri::testing::run_colibri("view " + (dir / "ok.csv").string() + " --video " + (dir / "noise.bin").string() +
                                                 " --port 0 --linger 0", dir.path());
  EXPECT_EQ(vid.status, 2);
  EXPECT_NE(vid.err.find("noise.bin: no PaVE frame"), std::string::npos) << vid.err;
  const auto fast = colibri::testing::run_colibri("view " + (dir / "ok.csv").string() + " --speed 0 --port 0 --linger 0", dir.path());
  EXPECT_EQ(fast.status, 2);
  EXPECT_NE(fast.err.find("--speed"), std::string::npos) << fast.err;
}

// A command's page address, from what it printed on stderr (it serves on any free port).
std::optional<int> served_port(const std::filesystem::path& err) {
  for (int i = 0; i < 400; ++i) {
    const std::string text = colibri::testing::read_text(err);
    const auto at = text.find("view: http://127.0.0.1:");
    if (at != std::string::npos && text.find('/', at + 23) != std::string::npos) return std::stoi(text.substr(at + 23));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return std::nullopt;
}

TEST(View, ARecordedFlightPlaysBackWithItsVideo) {
  // GIVEN a simulated flight's log, and the real drone's H.264 stream captured from its port 5555
  colibri::testing::TempDir dir;
  const auto video = colibri::testing::fixtures_dir() / "video/python-ardrone_tcp5555.capture";
  if (colibri::testing::fixtures_dir().empty()) GTEST_SKIP() << "the real capture is not in ../shared/fixtures: skipped";
  const auto log = dir / "hover.csv";
  ASSERT_EQ(colibri::testing::run_colibri("simulate hover --geometric --duration 4 --out " + log.string(), dir.path()).status, 0);
  // WHEN `colibri view` plays it at 4x with the video
  const auto err = dir / "view.err";
  const std::string cmd = std::string(COLIBRI_BINARY) + " view " + log.string() + " --video " + video.string() +
                          " --speed 4 --port 0 --linger 3 >" + (dir / "view.out").string() + " 2>" + err.string() + " &";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto port = served_port(err);
  ASSERT_TRUE(port) << colibri::testing::read_text(err);
  httplib::Client c("127.0.0.1", *port);
  // THEN the page gets the log's last row, and the camera the video's pictures
  const FlightLog fl = read_log(log);
  const std::string last_t = "\"t\":" + nlohmann::json(fl.rows.back().t).dump();
  std::string got;
  c.Get("/events", [&](const char* data, std::size_t n) {
    got.append(data, n);
    return got.find(last_t) == std::string::npos;
  });
  EXPECT_NE(got.find(last_t), std::string::npos);
  const auto frame = c.Get("/frame.jpg");
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->status, 200);
  EXPECT_EQ(frame->get_header_value("Content-Type"), "image/jpeg");
  EXPECT_GT(frame->body.size(), 5000u);
  EXPECT_TRUE(nlohmann::json::parse(c.Get("/info")->body)["camera"].get<bool>());
  EXPECT_TRUE(eventually([&] { return colibri::testing::read_text(err).find("played to the end") != std::string::npos; }));
}

TEST(View, TheEventsCarryTheRowsAsLogged) {
  // GIVEN rows at 200 Hz of the log's clock, one with a fix and one with an event
  Feed feed;
  ViewServer server(any_port(), info(), feed);
  for (int i = 0; i < 400; ++i) {
    LogRow r = row_at(0.005 * i);
    if (i == 100) {
      r.has_vis = true;
      r.vis = VisualFix{0.4, 0.25, -0.5};
    }
    if (i == 200) r.event = "safety: hover";
    feed.row(r);
  }
  // WHEN a page reads the stream
  httplib::Client c("127.0.0.1", server.port());
  std::string got;
  std::atomic<bool> enough{false};
  std::thread reader([&] {
    c.Get("/events", [&](const char* data, std::size_t n) {
      got.append(data, n);
      const std::size_t last = got.rfind("\"t\":1.995");
      enough = got.find("safety: hover") != std::string::npos && last != std::string::npos && got.find("\n\n", last) != std::string::npos;
      return !enough.load();
    });
  });
  ASSERT_TRUE(eventually([&] { return enough.load(); }));
  reader.join();
  // THEN its last update holds the last row to the bit, the fix and the event are in it, and the
  // strips get one point every 0.04 s of the log's clock, not 200 a second
  std::vector<nlohmann::json> msgs;  // the whole ones: the reader stopped in the middle of one
  for (std::size_t at = got.find("data: "), end = got.find("\n\n", at); at != std::string::npos && end != std::string::npos;
       at = got.find("data: ", end), end = got.find("\n\n", at))
    msgs.push_back(nlohmann::json::parse(got.substr(at + 6, end - at - 6)));
  const nlohmann::json& last = msgs.back();
  const LogRow want = row_at(0.005 * 399);
  EXPECT_EQ(last["now"]["t"].get<double>(), want.t);
  for (int a = 0; a < 4; ++a) {
    EXPECT_EQ(last["now"]["est"][a].get<double>(), want.est(a));
    EXPECT_EQ(last["now"]["ref"][a].get<double>(), want.ref(a));
    EXPECT_EQ(last["now"]["u"][a].get<double>(), want.u(a));
  }
  EXPECT_TRUE(last["now"]["gt"].is_null());
  std::size_t points = 0, fixes = 0;
  for (const auto& m : msgs) {
    points += m["pts"].size();
    fixes += m["fixes"].size();
  }
  EXPECT_EQ(fixes, 1u);
  EXPECT_GE(points, 49u);
  EXPECT_LE(points, 51u);
}

TEST(View, APageThatStopsReadingCostsTheFeedNothingAndIsLetGo) {
  // GIVEN a view that lets a browser go after 1 s without reading
  Feed feed(512);
  ViewOptions o = any_port();
  o.write_timeout_s = 1;
  ViewServer server(o, info(), feed);
  // AND two browsers that open the streams and never read them
  std::optional<StuckClient> events(std::in_place, server.port(), "/events"), camera(std::in_place, server.port(), "/camera.mjpg");
  ASSERT_TRUE(eventually([&] { return server.stats().clients == 2; }));
  // WHEN a flight feeds 1000 rows a second, each with an event (to fill the socket fast), and 30
  // images a second for 6 s
  cv::Mat img(360, 640, CV_8UC3);
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));  // noise: large JPEG images, to fill the socket fast
  long rss_at_2s = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 6000; ++i) {
    LogRow r = row_at(0.001 * i);
    r.event = std::string(150, 'e');
    feed.row(r);
    if (i % 33 == 0) feed.image(0.001 * i, img, nullptr);
    if (i == 2000) rss_at_2s = rss_kb();
    std::this_thread::sleep_until(t0 + std::chrono::microseconds(1000 * (i + 1)));
  }
  // THEN the view kept taking everything: no row was dropped for want of room, images went out
  EXPECT_EQ(feed.dropped_rows(), 0u);
  EXPECT_TRUE(eventually([&] { return server.stats().rows == 6000u; }));
  const ViewStats st = server.stats();
  // images at the camera's rate, not the updates': nearly all of the 182 offered (30 a second)
  if (!kAddressSanitizer) {
    EXPECT_GT(st.frames, 137u);
  }
  // AND what it holds for pages is bounded by its 20 s of history, and memory did not grow with
  // what the browsers did not read (6 s of JPEG noise is about 50 MB)
  const long grown_kb = rss_kb() - rss_at_2s;
  std::cout << "held " << st.history_bytes << " bytes of history; resident memory +" << grown_kb << " kB from 2 s to 6 s; "
            << st.frames << " images encoded\n";
  EXPECT_LT(st.history_bytes, 2u << 20);
  if (!kAddressSanitizer) {
    EXPECT_LT(grown_kb, 8 * 1024);
  }
  // AND the browsers were let go
  EXPECT_TRUE(eventually([&] { return server.stats().clients == 0; }));
}

TEST(View, ALockstepFlightWatchedByAPageAndAStuckOneLogsWhatItLogsUnwatched) {
  // GIVEN the same 5 s circle flown twice in lockstep, once watched: a page reading both streams
  // all along and another that stopped reading
  colibri::testing::TempDir dir;
  const auto m = missions::builtin("circle");
  auto fly_once = [&](int k, bool watched) {
    emulator::EmulatorOptions eo = lockstep_drone(k, *m);
    Drone drone(eo);
    LockstepLink up(eo);
    flight::FlightOptions fo;
    fo.duration_s = 5.0;
    Feed feed;
    std::optional<ViewServer> server;
    std::optional<StuckClient> stuck;
    std::atomic<bool> done{false};
    std::atomic<std::size_t> bytes{0};
    std::vector<std::thread> readers;
    if (watched) {
      server.emplace(any_port(), info(), feed);
      fo.watch = &feed;
      fo.image_watch = &feed;
      stuck.emplace(server->port(), "/camera.mjpg");
      for (const char* path : {"/events", "/camera.mjpg"})
        readers.emplace_back([&, path] {
          httplib::Client c("127.0.0.1", server->port());
          c.Get(path, [&](const char*, std::size_t n) {
            bytes += n;
            return !done.load();
          });
        });
    }
    const auto log = dir / ("flight" + std::to_string(k) + ".csv");
    const flight::FlightSummary s = colibri::testing::fly_logged(up.link, *m, fo, log);
    done = true;
    for (auto& t : readers) t.join();
    up.link.land();
    if (watched) {
      EXPECT_GT(bytes.load(), 100000u);  // the page got the flight: images and updates
      EXPECT_GT(server->stats().frames, 5u);
      EXPECT_EQ(feed.dropped_rows(), 0u);
    }
    EXPECT_EQ(s.end_reason, "");
    return colibri::testing::read_text(log);
  };
  const std::string plain = fly_once(0, false), watched = fly_once(1, true);
  // THEN the two logs are the same byte for byte
  EXPECT_GT(plain.size(), 10000u);
  EXPECT_EQ(plain, watched);
}

}  // namespace
}  // namespace colibri::view
