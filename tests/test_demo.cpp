// The main job end to end, as the README runs it: `colibri demo` writes a report whose every link
// resolves, and whose Tables I and II are the ones it prints and the ones `colibri report` finds
// in the logs it flew (nothing pasted in).
#include <gtest/gtest.h>

#include <regex>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "test_helpers.hpp"

namespace {

using colibri::testing::read_text;
using colibri::testing::TempDir;

// The four numbers of the markdown table row that starts with "| name |" after `from` in md.
std::vector<std::string> md_row(const std::string& md, const std::string& from, const std::string& name) {
  const auto at = md.find(from);
  if (at == std::string::npos) return {};
  const auto row = md.find("| " + name + " |", at);
  if (row == std::string::npos) return {};
  std::istringstream in(md.substr(row + name.size() + 4, md.find('\n', row) - row - name.size() - 4));
  std::vector<std::string> v;
  for (std::string cell; std::getline(in, cell, '|');) {
    std::istringstream c(cell);
    if (std::string x; c >> x) v.push_back(x);
  }
  return v;
}

// The four numbers the demo prints after "  name" under the table titled `title`.
std::vector<std::string> printed_row(const std::string& out, const std::string& title, const std::string& name) {
  const auto at = out.find(title + "\n");
  if (at == std::string::npos) return {};
  const auto row = out.find("  " + name + " ", at);
  if (row == std::string::npos) return {};
  std::istringstream in(out.substr(row + name.size() + 2, out.find('\n', row) - row - name.size() - 2));
  std::vector<std::string> v;
  for (std::string x; in >> x;) v.push_back(x);
  return v;
}

TEST(Demo, TheReportLinksWhatItFlewAndItsTablesComeFromTheLogs) {
  TempDir dir;
  const auto d = dir / "demo";
  const auto r = colibri::testing::run_colibri("demo --dir " + d.string(), dir.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("report: " + (d / "report.md").string()), std::string::npos) << r.out;
  const std::string md = read_text(d / "report.md");

  // Every link and figure of the report is a file the run wrote.
  const std::regex link(R"(\]\(([^)]+)\))");
  int links = 0;
  for (auto it = std::sregex_iterator(md.begin(), md.end(), link); it != std::sregex_iterator(); ++it, ++links)
    EXPECT_TRUE(std::filesystem::exists(d / (*it)[1].str())) << (*it)[1].str();
  EXPECT_GT(links, 0);
  // ... and among them each experiment's axes against their references and its top view, the
  // Fig. 2 report, Figs. 3 and 12, and the parameter file flown.
  for (const std::string f : {"hover/axes.png", "hover/topview.png", "waypoints/axes.png", "waypoints/topview.png", "circle/axes.png",
                              "circle/topview.png", "eight/axes.png", "eight/topview.png", "ident/report.md", "eight/estimation.png",
                              "tuned.yaml"})
    EXPECT_NE(md.find("](" + f + ")"), std::string::npos) << f;

  // Each experiment flew the emulator over the protocol, and the truth joined every row.
  for (const std::string m : {"hover", "waypoints", "circle", "eight"}) {
    EXPECT_NE(r.err.find("colibri fly " + m + " --params " + (d / "tuned.yaml").string()), std::string::npos) << m;
    EXPECT_TRUE(std::filesystem::exists(d / (m + "_truth.csv"))) << m;
  }

  // Tables I and II: printed as in the report, and what `colibri report` finds in the tuned logs.
  for (const auto& [mission, title, md_title] : {std::tuple<std::string, std::string, std::string>{"circle", "Table I, circle", "### Table I"},
                                                 {"eight", "Table II, figure eight", "### Table II"}}) {
    for (const std::string row : {"tuned, vs truth", "tuned, vs estimate", "untuned, vs truth", "paper"}) {
      const auto in_md = md_row(md, md_title, row);
      ASSERT_EQ(in_md.size(), 4u) << mission << " " << row;
      EXPECT_EQ(printed_row(r.out, title, row), in_md) << mission << " " << row;
    }
    const std::string flight = read_text(d / mission / "report.md");
    EXPECT_EQ(md_row(md, md_title, "tuned, vs truth"), md_row(flight, "### reference - truth", "RMSE")) << mission;
    EXPECT_EQ(md_row(md, md_title, "tuned, vs estimate"), md_row(flight, "### reference - filter estimate", "RMSE")) << mission;
  }
  EXPECT_EQ(md_row(md, "### Table I", "paper"), (std::vector<std::string>{"0.0645", "0.0655", "0.0374", "0.0162"}));
}

}  // namespace
