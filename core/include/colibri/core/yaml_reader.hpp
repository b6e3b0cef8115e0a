// The one strict reader of colibri's YAML files (parameter files and mission files, yaml-cpp):
// every key of a mapping must be read or it is reported as unknown, and every error is an
// InputError naming "file:line: key.path: what".
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>

#include <cstddef>
#include <initializer_list>
#include <set>
#include <string>
#include <string_view>

#include "colibri/core/types.hpp"

namespace colibri {

/// Parses YAML text; a syntax error names "name:line".
YAML::Node parse_yaml(std::string_view text, const std::string& name);
/// 1-based line of a node (0 when yaml-cpp has none).
int yaml_line(const YAML::Node& n);
/// The node at a key path below `n` ("measurement.z", "pushes[2].t"), or the deepest one found.
YAML::Node yaml_node_at(YAML::Node n, const std::string& key_path);

/// A mapping being read.
class YamlMap {
 public:
  /// `path`: the mapping's key path ("" at the top), `file`: the name in messages (must outlive the map).
  YamlMap(const YAML::Node& node, std::string path, const std::string& file);

  /// "file:line: where: msg", the line of `at`.
  [[noreturn]] void fail_at(const YAML::Node& at, const std::string& where, const std::string& msg) const;
  /// At the mapping itself: "file:line: path: msg".
  [[noreturn]] void fail(const std::string& msg) const;
  /// The key path of a key of this mapping.
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  /// Declares the mapping's keys, so that a missing one next to an unknown one a letter or two
  /// away is reported as that misspelling.
  void expect(std::initializer_list<const char*> keys);
  bool has(const char* key) const { return static_cast<bool>(node_[key]); }
  /// A key that must be there; marks it read.
  YAML::Node get(const char* key);
  /// A finite number (any range: the section's validate() judges values).
  double num(const char* key) { return to_num(get(key), join(key)); }
  /// num(key), or `fallback` when the key is absent.
  double num_or(const char* key, double fallback) { return has(key) ? num(key) : fallback; }
  double to_num(const YAML::Node& v, const std::string& where) const;
  /// A positive whole number (a pixel count).
  int integer(const char* key);
  std::string str(const char* key);
  /// A list of exactly N numbers.
  template <int N>
  Eigen::Matrix<double, N, 1> vec(const char* key) {
    return seq<N>(get(key), join(key));
  }
  template <int N>
  Eigen::Matrix<double, N, 1> seq(const YAML::Node& v, const std::string& where) const {
    if (!v.IsSequence() || v.size() != static_cast<std::size_t>(N))
      fail_at(v, where, "expected a list of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) out(i) = to_num(v[static_cast<std::size_t>(i)], where + "[" + std::to_string(i) + "]");
    return out;
  }
  /// The mapping under a key.
  YamlMap sub(const char* key) { return YamlMap(get(key), join(key), file_); }
  /// The list under a key (required); `what` says what its items are, for the message.
  YAML::Node list(const char* key, const char* what);
  /// Item i of a list under `key`, as a mapping.
  YamlMap item(const YAML::Node& list, const char* key, std::size_t i) const;
  /// Per-axis mapping {x, y, z, yaw} or {vx, vy, z, yaw}.
  Vec4 axes(const char* key, const char* const names[4]);
  /// Throws on the first key that was not read.
  void done() const;

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> used_;
  std::set<std::string> expected_;
};

}  // namespace colibri
