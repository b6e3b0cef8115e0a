// MATLAB files (v5, v7 and v7.3) as a table, through matio: a column map names, per series, a
// variable (VAR, or a struct's field, VAR.field) and, for a matrix, its column VAR(:,k) or its
// row VAR(k,:) (docs/formats.md).
#include <matio.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/importers/table.hpp"

namespace colibri::importers {
namespace {

struct MatFile {
  mat_t* mat = nullptr;
  ~MatFile() {
    if (mat) Mat_Close(mat);
  }
};
struct VarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarDeleter>;

// A series as the map names it: variable, struct fields, and a matrix's row or column (1-based).
struct SeriesName {
  std::string variable;
  std::vector<std::string> fields;
  enum class Pick { kWhole, kColumn, kRow } pick = Pick::kWhole;
  std::size_t index = 0;
};

SeriesName parse_series(const std::string& s, const std::string& where) {
  SeriesName n;
  std::string path = s;
  if (const auto open = s.find('('); open != std::string::npos) {
    const std::string inner = s.substr(open + 1, s.size() - open - 2);
    if (s.back() != ')') throw InputError(where + ": '" + s + "': expected VAR(:,k) or VAR(k,:)");
    path = s.substr(0, open);
    const auto comma = inner.find(',');
    if (comma == std::string::npos) throw InputError(where + ": '" + s + "': expected VAR(:,k) or VAR(k,:)");
    const std::string a = inner.substr(0, comma), b = inner.substr(comma + 1);
    const std::string& num = a == ":" ? b : a;
    if ((a == ":") == (b == ":")) throw InputError(where + ": '" + s + "': expected VAR(:,k) or VAR(k,:)");
    n.pick = a == ":" ? SeriesName::Pick::kColumn : SeriesName::Pick::kRow;
    const auto [end, ec] = std::from_chars(num.data(), num.data() + num.size(), n.index);
    if (ec != std::errc() || end != num.data() + num.size() || n.index < 1)
      throw InputError(where + ": '" + s + "': the index must be a whole number from 1");
  }
  std::size_t start = 0;
  for (;;) {
    const auto dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) throw InputError(where + ": '" + s + "': an empty variable or field name");
    if (n.variable.empty()) n.variable = part;
    else n.fields.push_back(part);
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return n;
}

std::string dims_text(const matvar_t* v) {
  std::string s;
  for (int i = 0; i < v->rank; ++i) {
    if (i) s += 'x';
    s += std::to_string(v->dims[i]);
  }
  return s;
}

// zlib compresses at most about 1032:1, so a variable cannot hold more bytes than this many per
// byte of its file (v7's compressed variables; an uncompressed one holds at most the file).
constexpr double kMaxInflation = 1032.0;

// Bytes a variable's header declares, from its dimensions alone (a struct's or a cell's: none
// of its own; its fields are checked as they are reached).
double declared_bytes(const matvar_t* v) {
  if (v->class_type == MAT_C_STRUCT || v->class_type == MAT_C_CELL) return 0.0;
  double n = 1.0;
  for (int i = 0; i < v->rank; ++i) n *= static_cast<double>(v->dims[i]);
  return n * static_cast<double>(Mat_SizeOfClass(v->class_type)) * (v->isComplex ? 2.0 : 1.0);
}

// A header that declares more than its file could hold: refused before matio sizes its buffers
// by it (a 4 kB file can declare a gigabyte).
void check_declared(const matvar_t* v, std::uintmax_t file_bytes, const std::string& what) {
  const double bytes = declared_bytes(v);
  if (bytes > kMaxInflation * static_cast<double>(file_bytes) + 65536.0)
    throw InputError(what + " declares a " + dims_text(v) + " array (" + format_fixed(bytes / 1e6, 1) + " MB), more than its " +
                     std::to_string(file_bytes) + "-byte file can hold: the file is damaged");
}

// The numbers of a numeric variable, column-major, as doubles.
std::vector<double> numbers(const matvar_t* v, const std::string& what) {
  if (v->isComplex) throw InputError(what + " is complex");
  // What matio read must hold every element the header declares.
  if (declared_bytes(v) > static_cast<double>(v->nbytes))
    throw InputError(what + " declares a " + dims_text(v) + " array but holds " + std::to_string(v->nbytes) + " bytes: the file is damaged");
  std::size_t n = 1;
  for (int i = 0; i < v->rank; ++i) n *= v->dims[i];
  std::vector<double> out(n);
  auto copy = [&](const auto* p) { std::transform(p, p + n, out.begin(), [](auto x) { return static_cast<double>(x); }); };
  switch (v->class_type) {
    case MAT_C_DOUBLE: copy(static_cast<const double*>(v->data)); break;
    case MAT_C_SINGLE: copy(static_cast<const float*>(v->data)); break;
    case MAT_C_INT8: copy(static_cast<const std::int8_t*>(v->data)); break;
    case MAT_C_UINT8: copy(static_cast<const std::uint8_t*>(v->data)); break;
    case MAT_C_INT16: copy(static_cast<const std::int16_t*>(v->data)); break;
    case MAT_C_UINT16: copy(static_cast<const std::uint16_t*>(v->data)); break;
    case MAT_C_INT32: copy(static_cast<const std::int32_t*>(v->data)); break;
    case MAT_C_UINT32: copy(static_cast<const std::uint32_t*>(v->data)); break;
    case MAT_C_INT64: copy(static_cast<const std::int64_t*>(v->data)); break;
    case MAT_C_UINT64: copy(static_cast<const std::uint64_t*>(v->data)); break;
    default: throw InputError(what + " is not numbers (a struct, cell, char or sparse array)");
  }
  if (n > 0 && !v->data) throw InputError(what + " holds no data");
  return out;
}


}  // namespace

bool is_mat_file(const std::filesystem::path& path) { return has_extension(path, ".mat"); }

Table read_mat(const std::filesystem::path& path, const TableMap& map) {
  Table t;
  t.source = path.string();
  // The series the map reads, once each, with the map's line that first names it.
  std::vector<std::pair<std::string, int>> wanted;
  auto want = [&](const ColumnRule& r) {
    if (r.kind != ColumnRule::Kind::kColumn) return;
    if (std::none_of(wanted.begin(), wanted.end(), [&](const auto& w) { return w.first == r.column; })) wanted.emplace_back(r.column, r.line);
  };
  want(map.time);
  for (const ColumnRule& r : map.rules) want(r);
  MatFile f;
  f.mat = Mat_Open(t.source.c_str(), MAT_ACC_RDONLY);
  if (!f.mat) throw InputError(t.source + ": cannot read it as a MATLAB file (v5, v7 or v7.3)");
  std::error_code size_error;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, size_error);
  if (size_error) throw InputError(t.source + ": cannot read it: " + size_error.message());
  std::size_t rows = 0;
  std::string first;
  std::map<std::string, Var> read;  // each variable read once, however many series it gives
  for (const auto& [name, line] : wanted) {
    const std::string where = map.source + ":" + std::to_string(line);
    const SeriesName sn = parse_series(name, where);
    Var& var = read[sn.variable];
    if (!var) {
      const Var info(Mat_VarReadInfo(f.mat, sn.variable.c_str()));
      if (info) check_declared(info.get(), file_bytes, t.source + ": " + sn.variable);
      var.reset(Mat_VarRead(f.mat, sn.variable.c_str()));
    }
    if (!var) {
      // Say what the file does hold: the likeliest fix is a name.
      std::string names;
      Mat_Rewind(f.mat);
      for (int i = 0; i < 20; ++i) {
        Var info(Mat_VarReadNextInfo(f.mat));
        if (!info) break;
        if (!names.empty()) names += ", ";
        names += info->name ? info->name : "?";
      }
      throw InputError(t.source + ": no variable '" + sn.variable + "' (" + where + "); it holds " +
                       (names.empty() ? std::string("none") : names));
    }
    const matvar_t* v = var.get();
    std::string what = t.source + ": " + sn.variable;
    for (const std::string& field : sn.fields) {
      if (v->class_type != MAT_C_STRUCT)
        throw InputError(what + " is not a struct, so it has no field '" + field + "' (" + where + ")");
      const matvar_t* next = Mat_VarGetStructFieldByName(const_cast<matvar_t*>(v), field.c_str(), 0);
      if (!next) throw InputError(what + " has no field '" + field + "' (" + where + ")");
      v = next;
      what += "." + field;
      check_declared(v, file_bytes, what);
    }
    if (v->rank != 2) throw InputError(what + " is a " + dims_text(v) + " array; name a vector, or a matrix's row or column (" + where + ")");
    const std::vector<double> all = numbers(v, what);
    const std::size_t nr = v->dims[0], nc = v->dims[1];
    std::vector<double> series;
    switch (sn.pick) {
      case SeriesName::Pick::kWhole:
        if (nr != 1 && nc != 1)
          throw InputError(what + " is a " + dims_text(v) + " matrix: name its column, " + name + "(:,k), or its row, " + name +
                           "(k,:) (" + where + ")");
        series = all;
        break;
      case SeriesName::Pick::kColumn:
        if (sn.index > nc) throw InputError(what + " has " + std::to_string(nc) + " columns, not " + std::to_string(sn.index) + " (" + where + ")");
        series.assign(all.begin() + static_cast<std::ptrdiff_t>((sn.index - 1) * nr), all.begin() + static_cast<std::ptrdiff_t>(sn.index * nr));
        break;
      case SeriesName::Pick::kRow:
        if (sn.index > nr) throw InputError(what + " has " + std::to_string(nr) + " rows, not " + std::to_string(sn.index) + " (" + where + ")");
        for (std::size_t c = 0; c < nc; ++c) series.push_back(all[(sn.index - 1) + c * nr]);
        break;
    }
    if (first.empty()) {
      first = name;
      rows = series.size();
    } else if (series.size() != rows) {
      throw InputError(t.source + ": " + name + " has " + std::to_string(series.size()) + " samples, " + first + " " +
                       std::to_string(rows) + ": every series must be as long (" + where + ")");
    }
    for (std::size_t i = 0; i < series.size(); ++i)
      if (!std::isfinite(series[i]))
        throw InputError(t.source + ": " + name + ", sample " + std::to_string(i + 1) + ": not a finite number (" + where + ")");
    t.names.push_back(name);
    t.columns.push_back(std::move(series));
  }
  if (rows == 0) throw InputError(t.source + ": the series the map names are empty");
  // A .mat has no lines: the place of a sample is its index, from 1.
  for (std::size_t i = 1; i <= rows; ++i) t.lines.push_back(i);
  return t;
}

Table read_source(const std::filesystem::path& path, const TableMap& map) {
  return is_mat_file(path) ? read_mat(path, map) : read_table(path);
}

}  // namespace colibri::importers
