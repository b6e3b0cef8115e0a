// The command line: the app, its groups (cmd_*.cpp), and the exit status.
#include "colibri/apps/cli.hpp"

#include <iostream>

#include "colibri/core/error.hpp"
#include "commands.hpp"

namespace colibri::apps {

int run(int argc, char** argv) {
  CLI::App app{"colibri: identify, tune and fly velocity-commanded quadrotors (AR.Drone 2.0)", "colibri"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every subcommand");
  const std::string cmdline = command_line(argc, argv);
  using Group = std::shared_ptr<void> (*)(CLI::App&, const std::string&);
  std::vector<std::shared_ptr<void>> groups;  // the options' storage, alive until the callbacks have run
  for (Group g : {add_params_commands, add_log_commands, add_simulate_commands, add_ident_commands, add_tune_commands,
                  add_report_commands, add_emulate_commands, add_fly_commands, add_link_commands, add_import_commands, add_navdata_commands,
                  add_vision_commands, add_demo_commands, add_view_commands})
    groups.push_back(g(app, cmdline));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CommandExit& e) {
    std::cout << e.message << std::endl;
    return e.status;
  } catch (const CLI::ParseError& e) {
    std::cerr << "colibri: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "colibri: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "colibri: failed: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace colibri::apps
