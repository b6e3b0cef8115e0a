// `colibri vision`: the visual mark: its drawing, and fixes from images.
#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "colibri/apps/marker_svg.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/params.hpp"
#include "colibri/vision/calibration.hpp"
#include "colibri/vision/colour_calibration.hpp"
#include "colibri/vision/marker.hpp"

namespace colibri::apps {
namespace {

struct VisionCommands {
  std::string cmdline;
  CLI::App* vision = nullptr;
  std::string svg_out, svg_params;
  CLI::App* marker = nullptr;
  std::vector<std::string> locate_images;
  std::string locate_params, locate_annotate;
  std::vector<double> locate_attitude{0.0, 0.0, 0.0};
  bool locate_json = false;
  CLI::App* locate = nullptr;
  std::vector<std::string> cal_images;
  std::string cal_board = "9x6", cal_params, cal_out;
  vision::ChessboardOptions cal;
  CLI::App* calibrate = nullptr;
  std::vector<std::string> colour_images;
  std::string colour_params, colour_out;
  CLI::App* colour = nullptr;
  void add(CLI::App& app);
  void add_calibrate();
  void add_calibrate_colour();
};

void VisionCommands::add(CLI::App& app) {
  vision = app.add_subcommand("vision", "The visual mark (docs/marker.md)");
  vision->require_subcommand(1);
  marker = vision->add_subcommand("marker", "Write a printable drawing of the mark, to scale (SVG)");
  marker->add_option("--out", svg_out, "SVG file to write")->required();
  marker->add_option("--params", svg_params, "parameter file (default: colibri params defaults)");
  marker->callback([&] {
    const Params p = load_params(svg_params);
    ensure_parent_dir(svg_out);
    write_file_atomic(svg_out, marker_svg(require_section(p.marker, p, "marker", "vision marker")));
  });

  locate = vision->add_subcommand("locate", "Find the mark in images and print each fix, or why there is none");
  locate->add_option("IMAGE", locate_images, "front-camera image(s), any format OpenCV reads")->required();
  locate->add_option("--params", locate_params, "parameter file (camera and marker sections; default: colibri params defaults)");
  locate->add_option("--attitude", locate_attitude, "roll,pitch,yaw of the drone at capture, rad (navdata); with it, a pose whose heading is more than 0.22 rad from the yaw is refused")
      ->expected(3)
      ->delimiter(',')
      ->capture_default_str();
  locate->add_option("--annotate", locate_annotate,
                     "write an annotated copy (blobs, matched ids, reprojected points); with several images, "
                     "each image's name is appended to this one's stem");
  locate->add_flag("--json", locate_json, "one JSON object per line: image, ok, x, y, z, yaw, reason");
  locate->callback([&] {
    const Params p = load_params(locate_params);
    const auto& cam = require_section(p.camera, p, "camera", "vision locate");
    const auto& mk = require_section(p.marker, p, "marker", "vision locate");
    if (!locate_annotate.empty()) ensure_parent_dir(locate_annotate);
    // Read every image before writing anything.
    std::vector<cv::Mat> images;
    for (const auto& f : locate_images) {
      if (!std::filesystem::is_regular_file(f)) throw InputError(f + ": no such image file");
      cv::Mat m = cv::imread(f, cv::IMREAD_COLOR);
      if (m.empty()) throw InputError(f + ": not an image OpenCV can read");
      images.push_back(m);
    }
    // The heading check needs the drone's yaw: only with --attitude.
    vision::VisionOptions vo;
    if (locate->count("--attitude") == 0) vo.max_heading_error_rad = 0.0;
    for (std::size_t i = 0; i < images.size(); ++i) {
      const auto obs = vision::locate_mark(images[i], locate_attitude[0], locate_attitude[1], locate_attitude[2], cam, mk, vo);
      if (locate_json) {
        std::cout << "{\"image\": " << json_string(locate_images[i]) << ", \"ok\": " << (obs.ok ? "true" : "false");
        if (obs.ok)
          std::cout << ", \"x\": " << format_double(obs.p_w_b(0)) << ", \"y\": " << format_double(obs.p_w_b(1))
                    << ", \"z\": " << format_double(obs.p_w_b(2)) << ", \"yaw\": " << format_double(obs.yaw_from_mark)
                    << ", \"reason\": null}\n";
        else
          std::cout << ", \"x\": null, \"y\": null, \"z\": null, \"yaw\": null, \"reason\": " << json_string(obs.reason) << "}\n";
      } else if (obs.ok) {
        std::cout << locate_images[i] << ": x " << fmt(obs.p_w_b(0)) << " m, y " << fmt(obs.p_w_b(1)) << " m (z "
                  << fmt(obs.p_w_b(2)) << " m, yaw " << fmt(obs.yaw_from_mark) << " rad from the mark; reprojection "
                  << fmt(obs.reprojection_rms_px, 2) << " px RMS)\n";
      } else {
        std::cout << locate_images[i] << ": no fix: " << obs.reason << "\n";
      }
      if (!locate_annotate.empty()) {
        std::filesystem::path out(locate_annotate);
        if (images.size() > 1)
          out = out.parent_path() / (out.stem().string() + "_" + std::filesystem::path(locate_images[i]).stem().string() +
                                     out.extension().string());
        cv::Mat a = images[i].clone();
        vision::annotate(a, obs);
        std::vector<uchar> buf;
        if (!cv::imencode(out.extension().string().empty() ? ".png" : out.extension().string(), a, buf))
          throw InputError(out.string() + ": cannot encode an image of this type");
        write_file_atomic(out, std::string(buf.begin(), buf.end()));
      }
    }
  });
  add_calibrate();
  add_calibrate_colour();
}

// "9x6": inner corners along a row and down a column.
void parse_board(const std::string& s, vision::ChessboardOptions& o) {
  const auto x = s.find('x');
  std::size_t a = 0, b = 0;
  try {
    if (x != std::string::npos) {
      o.corners_x = std::stoi(s.substr(0, x), &a);
      o.corners_y = std::stoi(s.substr(x + 1), &b);
    }
  } catch (const std::exception&) {
    a = 0;
  }
  if (x == std::string::npos || a != x || b != s.size() - x - 1)
    throw InputError("--board: expected COLSxROWS of inner corners, like 9x6, got \"" + s + "\"");
}

// Each file as an image (cv::imread `flags`), named by its path, and hashed into `inputs`.
std::vector<std::pair<std::string, cv::Mat>> read_images(const std::vector<std::string>& files, int flags, std::vector<InputRecord>& inputs) {
  std::vector<std::pair<std::string, cv::Mat>> images;
  for (const auto& f : files) {
    if (!std::filesystem::is_regular_file(f)) throw InputError(f + ": no such image file");
    cv::Mat m = cv::imread(f, flags);
    if (m.empty()) throw InputError(f + ": not an image OpenCV can read");
    images.emplace_back(f, std::move(m));
    inputs.push_back(hashed_input(f));
  }
  return images;
}

void VisionCommands::add_calibrate() {
  calibrate = vision->add_subcommand("calibrate-camera", "Calibrate the front camera from images of a printed chessboard (docs/marker.md)");
  calibrate->add_option("IMAGE", cal_images, "chessboard images, 10-20 of them, the board across the whole image and tilted")->required();
  calibrate->add_option("--board", cal_board, "inner corners along a row x down a column (OpenCV's and ROS's count)")->capture_default_str();
  calibrate->add_option("--square", cal.square_m, "side of one square as printed, m (measure it)")->required();
  calibrate->add_option("--params", cal_params, "parameter file to start from (default: colibri params defaults)");
  calibrate->add_option("--out", cal_out, "parameter file to write (atomically): --params with its camera intrinsics replaced")->required();
  calibrate->callback([&] {
    parse_board(cal_board, cal);
    cal.validate();
    Params p = cal_params.empty() ? default_file() : read_all_params(cal_params);
    std::vector<InputRecord> inputs;
    if (!cal_params.empty()) inputs.push_back(hashed_input(cal_params));
    const auto images = read_images(cal_images, cv::IMREAD_GRAYSCALE, inputs);
    const vision::CameraCalibration c = vision::calibrate_chessboard(images, cal, p.camera ? *p.camera : *default_params().camera);
    for (const std::string& f : c.failed) std::cerr << "vision calibrate-camera: " << f << ": no " << cal_board << " board found; left out\n";
    if (c.coverage < 0.75)
      std::cerr << "vision calibrate-camera: warning: the corners reached only " << fmt(16 * c.coverage, 0)
                << " of the image's 16 cells; the distortion is a guess where they did not: move and tilt the board into the corners\n";
    p.camera = c.camera;
    p.meta = new_meta(cmdline, inputs);
    ensure_parent_dir(cal_out);
    write_params(cal_out, p);
    const CameraParams& k = c.camera;
    std::cout << "calibrated from " << c.used.size() << " of " << images.size() << " images: " << k.width << "x" << k.height << " px, fx "
              << fmt(k.fx, 2) << ", fy " << fmt(k.fy, 2) << ", cx " << fmt(k.cx, 2) << ", cy " << fmt(k.cy, 2) << ", k1 " << fmt(k.distortion[0], 4)
              << ", k2 " << fmt(k.distortion[1], 4) << ", p1 " << fmt(k.distortion[2], 5) << ", p2 " << fmt(k.distortion[3], 5)
              << "; reprojection " << fmt(c.rms_px, 3) << " px RMS; corners in " << fmt(16 * c.coverage, 0)
              << " of 16 cells; the camera's place on the body kept; wrote " << cal_out << "\n";
  });
}

void VisionCommands::add_calibrate_colour() {
  colour = vision->add_subcommand("calibrate-colour",
                                  "Set the mark's colour thresholds from images of it in your room, with your light (docs/marker.md)");
  colour->add_option("IMAGE", colour_images, "front-camera images with the whole mark in view, from the places you will fly")->required();
  colour->add_option("--params", colour_params, "parameter file to start from (default: colibri params defaults)");
  colour->add_option("--out", colour_out, "parameter file to write (atomically): --params with marker.hsv_low and hsv_high replaced")
      ->required();
  colour->callback([&] {
    Params p = colour_params.empty() ? default_file() : read_all_params(colour_params);
    const CameraParams& cam = require_section(p.camera, p, "camera", "vision calibrate-colour");
    if (!p.marker) throw_missing_section(p, "marker", "vision calibrate-colour");
    MarkerParams& mark = *p.marker;
    std::vector<InputRecord> inputs;
    if (!colour_params.empty()) inputs.push_back(hashed_input(colour_params));
    const auto images = read_images(colour_images, cv::IMREAD_COLOR, inputs);
    const vision::ColourCalibration c = vision::calibrate_colour(images, cam, mark);
    std::size_t found = 0;
    for (const vision::ColourImage& im : c.images) {
      if (!im.found) {
        std::cerr << "vision calibrate-colour: " << im.name << ": " << im.reason << "; left out\n";
        continue;
      }
      ++found;
      std::cout << im.name << ": the mark's " << im.mark_px << " inner pixels " << fmt(100 * im.mark_in_range, 1) << " % in range; the rest "
                << fmt(100 * im.background_in_range, 3) << " % in range, in " << im.background_blobs << " blobs of "
                << static_cast<int>(mark.min_blob_area) << " px or more\n";
    }
    const auto v = [](const Vec3& x) { return "[" + fmt(x(0), 0) + ", " + fmt(x(1), 0) + ", " + fmt(x(2), 0) + "]"; };
    mark.hsv_low = c.hsv_low;
    mark.hsv_high = c.hsv_high;
    p.meta = new_meta(cmdline, inputs);
    ensure_parent_dir(colour_out);
    write_params(colour_out, p);
    std::cout << "hsv_low " << v(c.hsv_low) << ", hsv_high " << v(c.hsv_high) << (c.hsv_low(0) > c.hsv_high(0) ? " (the hue wraps at red)" : "")
              << " from " << found << " of " << images.size() << " images: the mark " << fmt(100 * c.mark_in_range, 1)
              << " % in range, the background " << fmt(100 * c.background_in_range, 3) << " %; wrote " << colour_out << "\n";
  });
}

}  // namespace

std::shared_ptr<void> add_vision_commands(CLI::App& app, const std::string& cmdline) { return make_group<VisionCommands>(app, cmdline); }

}  // namespace colibri::apps
