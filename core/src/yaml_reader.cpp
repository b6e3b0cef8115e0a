// The strict YAML reader (yaml_reader.hpp).
#include "colibri/core/yaml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "colibri/core/error.hpp"

namespace colibri {

YAML::Node parse_yaml(std::string_view text, const std::string& name) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::ParserException& e) {
    throw InputError(name + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
}

int yaml_line(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

YAML::Node yaml_node_at(YAML::Node n, const std::string& key_path) {
  std::stringstream ss(key_path);
  for (std::string part; std::getline(ss, part, '.');) {
    const auto br = part.find('[');
    const std::string key = part.substr(0, br);
    if (!n.IsMap() || !n[key]) return n;
    n = n[key];
    if (br != std::string::npos) {
      const std::size_t i = std::stoul(part.substr(br + 1));
      if (!n.IsSequence() || i >= n.size()) return n;
      n = n[i];
    }
  }
  return n;
}

YamlMap::YamlMap(const YAML::Node& node, std::string path, const std::string& file)
    : node_(node), path_(std::move(path)), file_(file) {
  if (!node_.IsMap()) fail("expected a mapping of keys");
}

void YamlMap::fail_at(const YAML::Node& at, const std::string& where, const std::string& msg) const {
  throw InputError(file_ + ":" + std::to_string(yaml_line(at)) + ": " + where + ": " + msg);
}

void YamlMap::fail(const std::string& msg) const { fail_at(node_, path_.empty() ? "<top>" : path_, msg); }

namespace {

// Edit distance of two short keys (a misspelling is one or two edits away).
std::size_t edits(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

YAML::Node YamlMap::get(const char* key) {
  used_.insert(key);
  YAML::Node v = node_[key];
  if (v) return v;
  // With the mapping's keys declared, a key that is there but is none of them, a letter or two
  // from this one, is the likelier mistake: name it.
  if (!expected_.empty())
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string k = it->first.Scalar();
      if (!expected_.count(k) && edits(k, key) <= 2)
        fail_at(it->first, join(k), std::string("unknown key (a misspelling of '") + key + "'?)");
    }
  fail_at(node_, join(key), "missing key");
}

double YamlMap::to_num(const YAML::Node& v, const std::string& where) const {
  if (!v.IsScalar()) fail_at(v, where, "expected a number");
  double x = 0.0;
  try {
    x = v.as<double>();
  } catch (const YAML::Exception&) {
    fail_at(v, where, "expected a number, got \"" + v.Scalar() + "\"");
  }
  if (!std::isfinite(x)) fail_at(v, where, "value is not finite");
  return x;
}

int YamlMap::integer(const char* key) {
  YAML::Node v = get(key);
  const double x = to_num(v, join(key));
  if (!(x > 0) || x != std::floor(x) || x > 100000) fail_at(v, join(key), "expected a positive whole number");
  return static_cast<int>(x);
}

std::string YamlMap::str(const char* key) {
  YAML::Node v = get(key);
  if (!v.IsScalar()) fail_at(v, join(key), "expected text");
  return v.Scalar();
}

YAML::Node YamlMap::list(const char* key, const char* what) {
  YAML::Node v = get(key);
  if (!v.IsSequence()) fail_at(v, join(key), std::string("expected a list of ") + what);
  return v;
}

YamlMap YamlMap::item(const YAML::Node& list, const char* key, std::size_t i) const {
  return YamlMap(list[i], join(key) + "[" + std::to_string(i) + "]", file_);
}

void YamlMap::expect(std::initializer_list<const char*> keys) {
  for (const char* k : keys) expected_.insert(k);
}

Vec4 YamlMap::axes(const char* key, const char* const names[4]) {
  YamlMap m = sub(key);
  m.expect({names[0], names[1], names[2], names[3]});
  Vec4 out;
  for (int i = 0; i < 4; ++i) out(i) = m.num(names[i]);
  m.done();
  return out;
}

void YamlMap::done() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (!used_.count(k)) fail_at(it->first, join(k), "unknown key");
  }
}

}  // namespace colibri
