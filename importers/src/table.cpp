// A numeric CSV table. Hand-rolled: Debian has no CSV library for C++, and these files hold
// numbers under a header, nothing quoted.
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <string_view>

#include "colibri/core/error.hpp"
#include "colibri/importers/table.hpp"

namespace colibri::importers {
namespace {

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::optional<std::size_t> Table::find(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return i;
  return std::nullopt;
}

Table read_table(const std::filesystem::path& path) {
  Table t;
  t.source = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(t.source + ": cannot read the file");
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!trimmed(line).empty()) break;
  }
  if (trimmed(line).empty()) throw InputError(t.source + ": empty file: expected a header line");
  std::set<std::string> seen;
  for (std::string_view name : split(line)) {
    const std::string n(trimmed(name));
    if (n.empty()) throw InputError(t.source + ":" + std::to_string(line_no) + ": an empty column name in the header");
    if (!seen.insert(n).second) throw InputError(t.source + ":" + std::to_string(line_no) + ": column '" + n + "' appears twice");
    t.names.push_back(n);
  }
  t.columns.resize(t.names.size());
  while (std::getline(in, line)) {
    ++line_no;
    if (trimmed(line).empty()) continue;
    const std::vector<std::string_view> cells = split(line);
    const std::string where = t.source + ":" + std::to_string(line_no);
    if (cells.size() != t.names.size())
      throw InputError(where + ": " + std::to_string(cells.size()) + " cells, the header has " + std::to_string(t.names.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string_view s = trimmed(cells[c]);
      double v = 0.0;
      const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
        throw InputError(where + ":" + std::to_string(c + 1) + ": column '" + t.names[c] + "': not a finite number: \"" +
                         std::string(s) + "\"");
      t.columns[c].push_back(v);
    }
    t.lines.push_back(line_no);
  }
  if (t.lines.empty()) throw InputError(t.source + ": no rows under the header");
  return t;
}

}  // namespace colibri::importers
