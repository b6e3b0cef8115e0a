// The demo's report (demo_report.hpp).
#include "colibri/report/demo_report.hpp"

#include <cstdio>
#include <sstream>

#include "colibri/core/files.hpp"
#include "colibri/report/paper.hpp"

namespace colibri::report {

std::string write_demo_report(const std::filesystem::path& dir, const std::map<std::string, FlightFigures>& figs, bool in_process,
                              const std::string& cmdline) {
  std::ostringstream md;
  md << "# colibri demo\n\nMade by `" << cmdline << "`: every number below comes from this run (fixed seeds).\n\n";
  md << "## 1. Identification (Fig. 2)\n\nA 90 s excitation flight of the `ardrone` plant fitted, a 60 s one held out: "
        "[ident/report.md](ident/report.md), parameter file [model.yaml](model.yaml).\n\n";
  md << "## 2. Tuning\n\nThe filter's standard deviations from a 60 s geometric-fix circle by the innovations' likelihood "
        "([filter.yaml](filter.yaml)), then kp and kd over circle, eight and waypoints, seeds 1-4, 30 s each "
        "([tuned.yaml](tuned.yaml)); each file's `meta` has the objective before and after. The experiments below fly "
        "tuned.yaml; the untuned rows fly model.yaml (the identified model with the default filter and gains).\n\n";
  md << "## 3. Flights\n\n" << (in_process ? "Every experiment flew the in-process simulator (`colibri simulate`, rendered "
                                             "images, marker vision, filter, controller)."
                                           : "Every experiment flew `colibri fly --lockstep` against `colibri emulate --lockstep` "
                                             "on 127.0.0.1: AT commands and navdata over UDP, the camera as H.264 in PaVE "
                                             "frames over TCP, the drone's state machine, take-off and landing. Lockstep: the "
                                             "emulator waits for the answer to each navdata packet, so a flight is the same "
                                             "on every run and faster than real time. The emulator's ground truth "
                                             "(`emulate --truth`) is joined to each log by `colibri log add-truth`.")
     << "\n\n";
  md << "## 4. Tables I and II\n\nRMSE after 5 s, reference minus truth (what the vehicle did) and reference minus "
        "estimate (what the paper could measure), against the paper's published numbers.\n\n";
  const char* axis[4] = {"x (m)", "y (m)", "z (m)", "yaw (rad)"};
  std::ostringstream tables;
  for (const PaperTable* t : {&kTableI, &kTableII}) {
    const std::string m = t->mission;
    const auto& f = figs.at(m);
    tables << t->name << ", " << t->title << "\n";
    md << "### " << t->name << ": " << t->title << "\n\n| RMSE |";
    for (const char* a : axis) md << " " << a << " |";
    md << "\n|---|---|---|---|---|\n";
    auto row = [&](const std::string& name, const double* v) {
      md << "| " << name << " |";
      char line[160];
      std::snprintf(line, sizeof line, "  %-22s %8.4f %8.4f %8.4f %9.4f\n", name.c_str(), v[0], v[1], v[2], v[3]);
      tables << line;
      for (int i = 0; i < 4; ++i) md << " " << format_fixed(v[i], 4) << " |";
      md << "\n";
    };
    const auto& fu = figs.at(m + "_untuned");
    double vt[4], ve[4], vu[4];
    for (int i = 0; i < 4; ++i) {
      vt[i] = (*f.tracking_truth)[static_cast<std::size_t>(i)].rmse;
      ve[i] = f.tracking_est[static_cast<std::size_t>(i)].rmse;
      vu[i] = (*fu.tracking_truth)[static_cast<std::size_t>(i)].rmse;
    }
    row("tuned, vs truth", vt);
    row("tuned, vs estimate", ve);
    row("untuned, vs truth", vu);
    const double paper[4] = {t->rmse(0), t->rmse(1), t->rmse(2), t->rmse(3)};
    row("paper", paper);
    md << "\n![" << m << "](" << m << "/axes.png)\n\n![" << m << " top view](" << m << "/topview.png)\n\n";
  }
  md << "## 5. Experiments 1 and 2\n\n[hover](hover/report.md) (three pushes of 0.5 m/s), "
        "[waypoints](waypoints/report.md) (the house).\n\n![hover](hover/axes.png)\n\n![hover top view](hover/topview.png)\n\n"
        "![house](waypoints/axes.png)\n\n![house top view](waypoints/topview.png)\n\n";
  md << "## 6. Odometry, filter, vision and truth (Figs. 3 and 12)\n\n![eight](eight/estimation.png)\n\n";
  md << "## Parameter files\n\n[model.yaml](model.yaml): the default parameter file with the identified `model`; "
        "[filter.yaml](filter.yaml): that with the tuned `filter`; [tuned.yaml](tuned.yaml): that with the tuned "
        "`controller`, the file the experiments flew. Each `meta` records the command, the inputs' SHA-256 and the "
        "figures of its step.\n\n```yaml\n" << [&] {
          const auto b = read_file_bytes(dir / "tuned.yaml");
          return std::string(b.begin(), b.end());
        }() << "```\n";
  write_file_atomic(dir / "report.md", md.str());
  return tables.str();
}

}  // namespace colibri::report
