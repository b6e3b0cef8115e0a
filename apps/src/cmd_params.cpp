// `colibri params`: parameter files: defaults and check.
#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/core/camera_info.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/params.hpp"

namespace colibri::apps {
namespace {

struct ParamsCommands {
  std::string cmdline;
  CLI::App* params = nullptr;
  std::string defaults_out, defaults_model = "identified";
  CLI::App* defaults = nullptr;
  std::string check_file;
  CLI::App* pcheck = nullptr;
  std::string camera_from, camera_params, camera_out;
  CLI::App* pcamera = nullptr;
  void add(CLI::App& app);
};

void ParamsCommands::add(CLI::App& app) {
  params = app.add_subcommand("params", "Parameter files (docs/formats.md)");
  params->require_subcommand(1);
  defaults = params->add_subcommand("defaults", "Print (or write) a complete default parameter file");
  defaults->add_option("--out", defaults_out, "write here (atomically) instead of printing");
  defaults->add_option("--model", defaults_model,
                       "the model section: identified (the default drone as identification finds it) or paper (the paper's "
                       "group's constants, zero delays)")
      ->capture_default_str();
  defaults->callback([&] {
    Params p = default_file();
    if (defaults_model == "paper") p.model = paper_model();
    else if (defaults_model != "identified")
      throw InputError("--model: unknown model \"" + defaults_model + "\" (expected identified or paper)");
    p.meta.created = utc_timestamp_now();
    p.meta.command = cmdline;
    if (defaults_out.empty()) std::cout << emit_params(p);
    else write_params(defaults_out, p);
  });
  pcamera = params->add_subcommand("camera", "Take the camera's intrinsics from a ROS camera_info YAML (camera_calibration, ardrone_autonomy)");
  pcamera->add_option("--from", camera_from, "ROS camera_info YAML (plumb_bob)")->required();
  pcamera->add_option("--params", camera_params, "parameter file to start from (default: colibri params defaults)");
  pcamera->add_option("--out", camera_out, "parameter file to write (atomically): --params with its camera intrinsics replaced")->required();
  pcamera->callback([&] {
    Params p = camera_params.empty() ? default_file() : read_all_params(camera_params);
    std::vector<InputRecord> inputs;
    if (!camera_params.empty()) inputs.push_back(hashed_input(camera_params));
    const CameraParams base = p.camera ? *p.camera : *default_params().camera;
    const CameraParams c = read_camera_info(camera_from, base);
    inputs.push_back(hashed_input(camera_from));
    p.camera = c;
    p.meta = new_meta(cmdline, inputs);
    ensure_parent_dir(camera_out);
    write_params(camera_out, p);
    std::cout << camera_from << ": " << c.width << "x" << c.height << " px, fx " << fmt(c.fx, 3) << ", fy " << fmt(c.fy, 3) << ", cx "
              << fmt(c.cx, 3) << ", cy " << fmt(c.cy, 3) << ", k1 " << fmt(c.distortion[0], 4) << "; the camera's place on the body kept; wrote "
              << camera_out << "\n";
  });
  pcheck = params->add_subcommand("check", "Validate a parameter file and list its sections");
  pcheck->add_option("FILE", check_file, "parameter file")->required();
  pcheck->callback([&] {
    const Params p = read_all_params(check_file);
    std::cout << check_file << ": valid " << p.meta.schema << "; sections:";
    if (p.model) std::cout << " model";
    if (p.filter) std::cout << " filter";
    if (p.controller) std::cout << " controller";
    if (p.camera) std::cout << " camera";
    if (p.marker) std::cout << " marker";
    if (p.sim) std::cout << " sim";
    std::cout << " meta\n";
  });
}

}  // namespace

std::shared_ptr<void> add_params_commands(CLI::App& app, const std::string& cmdline) { return make_group<ParamsCommands>(app, cmdline); }

}  // namespace colibri::apps
