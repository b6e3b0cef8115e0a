// `colibri ident`: identification of K1..K8 and the delays, with the Fig. 2 report.
#include "commands.hpp"

#include <filesystem>
#include <optional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "colibri/core/error.hpp"
#include "colibri/ident/identify.hpp"
#include "colibri/report/ident_report.hpp"

namespace colibri::apps {
namespace {

struct IdentCommands {
  std::string cmdline;
  std::vector<std::string> ident_logs, validate_logs;
  std::string ident_out, ident_params, ident_report, ident_loss = "huber", ident_start = "paper", ident_axes;
  ident::IdentOptions io;
  CLI::App* idc = nullptr;
  void add(CLI::App& app);
};

// What the fit used, for the person to check against what they flew.
void print_segments(const ident::IdentResult& r) {
  std::cout << "fitted " << r.samples << " samples in " << r.segments.size() << " segments, " << r.windows << " windows per axis";
  if (r.noise_windows > 0) std::cout << " (z and yaw by prediction error: " << r.noise_windows << ")";
  std::cout << ":";
  for (std::size_t i = 0; i < r.segments.size() && i < 8; ++i) {
    const ident::SegmentUse& u = r.segments[i];
    std::cout << (i ? ", " : " ") << std::filesystem::path(u.source).filename().string() << " " << fmt(u.t0, 2) << "-" << fmt(u.t1, 2) << " s";
  }
  if (r.segments.size() > 8) std::cout << ", ... (" << r.segments.size() - 8 << " more)";
  std::cout << "\n";
}

void IdentCommands::add(CLI::App& app) {
  idc = app.add_subcommand("ident", "Identify K1..K8 and the input delays of model (2)/(3) from flight logs (docs/ident.md)");
  idc->add_option("LOG", ident_logs, "training flight logs (fitted jointly)")->required();
  idc->add_option("--out", ident_out, "parameter file to write (atomically): --params with its model section replaced")->required();
  idc->add_option("--params", ident_params, "base parameter file (default: colibri params defaults)");
  idc->add_option("--validate", validate_logs, "held-out flight logs to compute the figures on");
  idc->add_option("--report", ident_report, "directory for report.md and the Fig. 2 plots (PNG, SVG; needs gnuplot)");
  idc->add_option("--axes", ident_axes,
                  "axes to identify, e.g. z,yaw (vx and vy together); default: every axis the logs excite, the others kept from --params");
  idc->add_option("--loss", ident_loss, "robust loss on each sample: huber, cauchy or none")->capture_default_str();
  idc->add_option("--loss-scale", io.loss_scale, "robust loss scale, in noise standard deviations")->capture_default_str();
  idc->add_option("--window", io.window_s, "multiple-shooting window, s")->capture_default_str();
  idc->add_option("--delay-max", io.delay_max_s, "largest input delay searched, s")->capture_default_str();
  idc->add_option("--start", ident_start, "where K1..K8 start: paper (its values), ones (all 1) or params (the --params file's)")
      ->capture_default_str();
  idc->add_flag("--from-hover", io.from_hover,
                "the logs start from a hover: no command before each log's first row (a pulse test's first pulse)");
  idc->add_flag("--disturbance", io.disturbance,
                "fit z and yaw by prediction error, with a noise model for the air's wander (closed-loop flights)");
  idc->add_option("--noise-window", io.noise_window_s, "with --disturbance: the z and yaw windows, s")->capture_default_str();
  idc->add_flag("--force", io.force,
                "fit logs whose times look like arrival times, and write a model that would be refused (its reasons go to meta.warnings)");
  idc->callback([&] {
    io.loss = ident::parse_loss(ident_loss);
    if (!io.disturbance && idc->count("--noise-window") > 0) throw InputError("--noise-window: only with --disturbance");
    if (!ident_axes.empty()) io.axes = ident::parse_axes(ident_axes);
    Params p = load_params(ident_params);
    if (p.model) io.keep = *p.model;  // what an axis not identified keeps
    if (ident_start == "ones") io.k_start = Vec8::Ones();
    else if (ident_start == "params") {
      if (ident_params.empty()) throw InputError("--start params needs --params FILE (the constants to start from)");
      if (!p.model) throw InputError(ident_params + ": --start params needs a model section");
      io.k_start = p.model->K;
    }
    else if (ident_start != "paper")
      throw InputError("--start: unknown start \"" + ident_start + "\" (expected paper, ones or params)");
    io.validate();
    // Read and hash every input before any work, so bad input fails before anything is written.
    std::vector<InputRecord> inputs;
    const std::vector<FlightLog> train = read_hashed_logs(ident_logs, inputs);
    const std::vector<FlightLog> valid = read_hashed_logs(validate_logs, inputs);
    ensure_parent_dir(ident_out);
    const auto r = ident::identify(train, io);
    std::optional<ident::Figures> vf;
    std::vector<ident::Segment> vsegs;
    if (!valid.empty()) {
      vsegs = ident::make_segments(valid, ident::figures_cut(io));
      vf = ident::evaluate(vsegs, r.model);
    }
    for (const auto& w : r.warnings) std::cerr << "colibri: warning: " << w << "\n";
    print_segments(r);
    const std::vector<std::string> refuse = ident::refusal_reasons(r, vf);
    if (!refuse.empty() && !io.force) {
      std::cout << report::ident_table(r, vf);
      for (const auto& why : refuse) std::cerr << "colibri: ident: " << why << "\n";
      throw CommandExit{kExitRefused, "ident: refused to write " + ident_out + ": " + refuse.front() +
                                          (refuse.size() > 1 ? " (and " + std::to_string(refuse.size() - 1) + " more above)" : "") +
                                          "; --force writes it anyway"};
    }
    p.model = r.model_with_sigma();
    p.meta = new_meta(cmdline, inputs);
    p.meta.figures = ident::meta_figures(r, vf);
    for (const auto& why : refuse) p.meta.warnings.push_back("written with --force: " + why);
    for (const auto& w : r.warnings)
      if (w.rfind("not identified: ", 0) == 0) p.meta.warnings.push_back(w);
    if (!ident_report.empty()) {
      const bool validation = !vsegs.empty();
      report::write_ident_report(ident_report, r, vf, validation ? vsegs : ident::make_segments(train, ident::figures_cut(io)),
                                 validation, cmdline);
    }
    write_params(ident_out, p);
    std::cout << report::ident_table(r, vf);
    std::cout << "wrote " << ident_out << (ident_report.empty() ? "" : " and " + ident_report + "/report.md") << "\n";
  });
}

}  // namespace

std::shared_ptr<void> add_ident_commands(CLI::App& app, const std::string& cmdline) { return make_group<IdentCommands>(app, cmdline); }

}  // namespace colibri::apps
