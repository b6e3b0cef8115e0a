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
  void add(CLI::App& app);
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
  locate->add_option("--attitude", locate_attitude, "roll,pitch,yaw of the drone at capture, rad (navdata)")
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
    for (std::size_t i = 0; i < images.size(); ++i) {
      const auto obs = vision::locate_mark(images[i], locate_attitude[0], locate_attitude[1], locate_attitude[2], cam, mk);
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
}

}  // namespace

std::shared_ptr<void> add_vision_commands(CLI::App& app, const std::string& cmdline) { return make_group<VisionCommands>(app, cmdline); }

}  // namespace colibri::apps
