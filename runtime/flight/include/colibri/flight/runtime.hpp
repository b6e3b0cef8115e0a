// The flight loop: one loop for every backend. A Link delivers navdata, visual fixes and images and
// takes commands; the loop runs the filter, the delay-compensated controller and the in-loop
// safety, and logs every cycle (paper Fig. 7, docs/runtime.md).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "colibri/control/controller.hpp"
#include "colibri/core/consistency.hpp"
#include "colibri/core/flight_log.hpp"
#include "colibri/core/params.hpp"
#include "colibri/core/types.hpp"
#include "colibri/core/watch.hpp"
#include "colibri/estimation/estimator.hpp"
#include "colibri/flight/excitation.hpp"
#include "colibri/flight/safety.hpp"
#include "colibri/missions/mission.hpp"
#include "colibri/vision/marker.hpp"
#include "colibri/vision/watch.hpp"

namespace colibri::flight {

/// How a navdata sample came over a drone's link: the log's link group.
struct NavLinkInfo {
  std::uint32_t seq = 0;  ///< the packet's sequence number
  double t_rx = 0.0;      ///< s, its arrival, link clock
  std::string state;      ///< the drone's state (kDroneStates)
  int battery_percent = -1;  ///< the drone's battery; -1: not known
};

/// Why a flight ended. The command line gives each its own exit status (README).
enum class EndCause {
  kCompleted,     ///< the mission flew to its end
  kStopped,       ///< an interrupt or terminate signal (Ctrl-C)
  kBox,           ///< the estimate left the box
  kEstimateLost,  ///< the estimate stayed lost (no mark) until the safety landed
  kLinkLost,      ///< navdata silent: the link's failsafe
  kBattery,       ///< low battery
  kEmergency,     ///< the drone reports an emergency
  kTakeOff,       ///< no steady flight after take-off
  kLinkEnded,     ///< the backend ended (a simulation's or replay's end, the emulator gone in lockstep)
  kStalled,       ///< the control loop stalled until the link's keep-alive landed the drone
};
struct FlightEnd {
  EndCause cause = EndCause::kCompleted;
  std::string reason;  ///< for people: what happened, with its figures
};

/// What arrived from the vehicle since the last receive().
struct LinkInput {
  double t = 0.0;                     ///< s, link time of arrival
  std::optional<NavSample> nav;       ///< a navdata sample
  std::optional<VisualFix> fix;       ///< a visual fix (with its capture time), from a backend that makes them
  struct Image {
    double t_capture = 0.0;  ///< s, link time the image was taken
    cv::Mat bgr;             ///< front camera, CV_8UC3
  };
  std::optional<Image> image;         ///< a front-camera image, for the marker vision
  std::optional<TruthState> truth;    ///< ground truth, when the backend knows it (simulation)
  std::optional<NavLinkInfo> link;    ///< with nav, from a drone's link
  std::string event;                  ///< what the link did (a failsafe), for the log's event column
};

/// Appends e to a row's (or a link's) events, "; " between two.
void add_event(std::string& events, std::string_view e);

/// A vehicle: the in-process simulator here, the AR.Drone's Wi-Fi protocol behind the same calls.
class Link {
 public:
  virtual ~Link() = default;
  /// Waits for the next input; false when the link has ended, with in.t the link time then and
  /// in.event what happened since the last input.
  virtual bool receive(LinkInput& in) = 0;
  /// Sends u (each in [-1, 1]) at link time t; in force until the next one. With `hover`, the
  /// drone's own hover instead (AR.Drone: PCMD flag 0, a position hold on its optical flow).
  virtual void send(double t, const Vec4& u, bool hover) = 0;
  /// Why receive() returned false.
  virtual FlightEnd end() const { return {EndCause::kLinkEnded, "the link ended"}; }
};

/// Per axis group, act on the state predicted over the group's input delay and on the reference
/// there (a Smith predictor with model (3)); off: the paper's law on the current estimate. Default:
/// z and yaw only, where model (3) is the plant to within 0.5 % VAF; horizontally the firmware's
/// attitude loop is not a pure delay, and the prediction's error costs more than the delay it
/// removes (docs/runtime.md has the figures).
struct DelayCompensation {
  bool horizontal = false;
  bool z = true;
  bool yaw = true;
};
/// "none" (the paper's law as printed), "vertical" (z and yaw) or "all"; else InputError.
DelayCompensation parse_delay_compensation(const std::string& s);

/// The disturbance acceleration the law cancels (world frame, m/s^2; docs/runtime.md): the
/// filter's d, with a decaying d_z (`disturbance_z_time`) taken as expected h_z s ahead, when the
/// command lands.
Vec3 cancelled_disturbance(const estimation::FilterState& s, const FilterParams& f, double h_z);

/// A stretch of mission time, s: [from_s, to_s).
struct TimeWindow {
  double from_s = 0.0, to_s = 0.0;
  bool contains(double t) const { return t >= from_s && t < to_s; }
};

/// The loop's queues over a stretch of flight, for a long flight's watch: each at its largest.
struct LoopGauges {
  double t = 0.0;          ///< s, link time of the reading
  double mission_s = 0.0;  ///< s of mission time
  estimation::EstimatorQueues estimator;
};

struct FlightOptions {
  estimation::EstimatorOptions estimator;
  DelayCompensation delay_compensation;
  /// Cancel the disturbance the filter estimates (its `disturbance_xy` and `disturbance_z` states,
  /// when on) in the inverse dynamics and in the delay predictor. No such state on: nothing to cancel.
  bool cancel_disturbance = true;
  SafetyOptions safety;
  double duration_s = 60.0;  ///< s, mission time flown
  /// Vision hidden over this window of mission time (the images' capture times): fixes dropped
  /// before the filter.
  std::optional<TimeWindow> vision_off;
  vision::VisionOptions vision;
  /// Run the marker vision on its own thread, off the control path (a real link: images come in
  /// real time and a cycle must not wait 2 ms for one). Off: in the loop, deterministic (simulation).
  bool vision_thread = false;
  double score_after_s = 5.0;  ///< s, settling time left out of the summary's tracking figures
  /// After the mission (or on leaving the box), with the estimate good: hold the point reached
  /// with the controller until the horizontal speed estimate is under brake_speed (m/s), for at
  /// most brake_max_s (s; 0: no brake). A drone that lands on the way brakes less than the
  /// AR.Drone's hover does (docs/runtime.md).
  double brake_max_s = 3.0;
  double brake_speed = 0.1;
  /// An identification flight (`fly excite`): the mission held with the hold's gains and the
  /// excitation added to the command.
  std::optional<ExcitationOptions> excitation;
  /// Called every gauge_every_s (s of link time) with the loop's gauges since the last call, from
  /// the loop's thread; nothing when empty.
  std::function<void(const LoopGauges&)> gauge;
  double gauge_every_s = 60.0;
  /// The live view (docs/view.md): every row, event and cycle's margins as they are logged, and
  /// every image the vision looked at (from the vision's thread when it has one); none when null.
  FlightWatcher* watch = nullptr;
  vision::ImageWatcher* image_watch = nullptr;
  void validate() const;  ///< throws InputError naming the bad field
};

struct FlightSummary {
  std::uint64_t cycles = 0;          ///< control cycles (navdata samples)
  double flown_s = 0.0;              ///< s of mission time, to the last cycle
  std::uint64_t saturated = 0;       ///< cycles with any command saturated
  std::uint64_t safety_hovers = 0;   ///< cycles commanded to hover by the safety
  std::uint64_t images = 0;          ///< images the vision looked at
  std::uint64_t bad_observations = 0;  ///< images without a fix (not four blobs, no upright pose, ...)
  std::uint64_t windowed = 0;          ///< fixes found in the tracking window, the whole image unread
  estimation::FilterStats filter;
  double heading_offset = 0.0;       ///< rad, the navdata yaw's offset estimated at the end
  /// Reference minus truth after FlightOptions::score_after_s (backends that know the truth):
  /// per axis x, y, z, yaw, the RMSE and the largest error; and the cycles counted.
  Vec4 tracking_rmse = Vec4::Zero();
  Vec4 tracking_max = Vec4::Zero();
  std::uint64_t scored_cycles = 0;
  std::uint64_t scored_saturated = 0;  ///< of those, cycles with any command saturated
  /// The filter's NEES against the truth over the same cycles, once a second (EstimateScore), and
  /// per state the mean normalized squared error.
  Consistency nees;
  Vec8 nees_per_state = Vec8::Zero();
  std::uint64_t fixes_logged = 0;    ///< visual fixes in the log's rows (one a row: fewer than fused when two came in one cycle)
  double brake_s = 0.0;              ///< s braked after the mission (FlightOptions::brake_max_s)
  std::optional<Vec2> last_position_w;  ///< m, world frame: the estimate's x, y at the last cycle
  std::array<std::uint64_t, 4> sign_changes{};  ///< per channel, sign changes of the command sent
  double excited_s = 0.0;            ///< s of mission time with the excitation on (FlightOptions::excitation)
  double excitation_amplitude = 0.0;  ///< the excitation's amplitude flown, every channel
  std::array<std::uint64_t, 4> excitation_guarded{};  ///< per channel, levels the guards dropped
  /// Why the flight ended before its mission did: empty, and kCompleted, when it flew it all.
  std::string end_reason;
  EndCause end_cause = EndCause::kCompleted;
};

/// Flies mission m over the link for o.duration_s: per navdata sample, predict and update the
/// filter, fuse any fix, compute eq. (12) on the (delay-compensated) estimate, saturate, check the
/// safety, send, and log the row (every column group but vis, which is written when a fix arrives).
/// An event with no navdata sample (a link gone silent, the link's end) is logged as an event row.
/// Needs the `model`, `filter` and `controller` sections of p.
FlightSummary fly(Link& link, const missions::Mission& m, const Params& p, const FlightOptions& o, LogWriter* log);

/// Groups the flight loop logs.
LogGroups flight_log_groups();

}  // namespace colibri::flight
