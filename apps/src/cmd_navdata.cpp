// `colibri navdata`: navdata packets decoded.
#include "commands.hpp"

#include <filesystem>
#include <iostream>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "colibri/ardrone/navdata.hpp"
#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"

namespace colibri::apps {
namespace {

struct NavdataCommands {
  std::string cmdline;
  CLI::App* navdata = nullptr;
  std::string navdata_file;
  CLI::App* ndecode = nullptr;
  void add(CLI::App& app);
};

void NavdataCommands::add(CLI::App& app) {
  navdata = app.add_subcommand("navdata", "AR.Drone navdata (docs/real-drone.md)");
  navdata->require_subcommand(1);
  ndecode = navdata->add_subcommand("decode", "Print the packets of a file (one or more back to back) as JSON lines");
  ndecode->add_option("FILE", navdata_file, "navdata packets as received on UDP 5554")->required();
  ndecode->callback([&] {
    const std::vector<std::uint8_t> bytes = read_file_bytes(navdata_file);
    std::size_t at = 0;
    std::string out;  // printed whole: a bad packet further on leaves nothing half-written
    for (int n = 1; at < bytes.size(); ++n) {
      try {
        const ardrone::NavdataPacket p = ardrone::decode_navdata(std::span<const std::uint8_t>(bytes).subspan(at));
        out += ardrone::navdata_json(p) + "\n";
        at += p.size;
      } catch (const InputError& e) {
        throw InputError(navdata_file + ": packet " + std::to_string(n) + " at file byte " + std::to_string(at) + ": " + e.what());
      }
    }
    std::cout << out;
  });
}

}  // namespace

std::shared_ptr<void> add_navdata_commands(CLI::App& app, const std::string& cmdline) { return make_group<NavdataCommands>(app, cmdline); }

}  // namespace colibri::apps
