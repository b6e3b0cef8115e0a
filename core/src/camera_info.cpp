// ROS camera_info YAML into the camera section, through the one strict YAML reader.
#include "colibri/core/camera_info.hpp"

#include <cstdint>
#include <string_view>
#include <vector>

#include "colibri/core/error.hpp"
#include "colibri/core/files.hpp"
#include "colibri/core/yaml_reader.hpp"

namespace colibri {
namespace {

// A {rows, cols, data} matrix of ROS's YAML, checked to be rows x cols, row-major.
template <int R, int C>
Eigen::Matrix<double, R * C, 1> matrix(YamlMap& top, const char* key) {
  YamlMap m = top.sub(key);
  m.expect({"rows", "cols", "data"});
  if (m.integer("rows") != R || m.integer("cols") != C)
    m.fail("expected a " + std::to_string(R) + "x" + std::to_string(C) + " matrix");
  const Eigen::Matrix<double, R * C, 1> v = m.vec<R * C>("data");
  m.done();
  return v;
}

}  // namespace

CameraParams read_camera_info(const std::filesystem::path& path, const CameraParams& base) {
  const std::string file = path.string();
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  const YAML::Node root = parse_yaml(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), file);
  if (!root.IsMap()) throw InputError(file + ":1: expected a ROS camera_info mapping (image_width, camera_matrix, ...)");
  YamlMap top(root, "", file);
  top.expect({"image_width", "image_height", "camera_name", "camera_matrix", "distortion_model", "distortion_coefficients",
              "rectification_matrix", "projection_matrix"});
  CameraParams c = base;
  c.width = top.integer("image_width");
  c.height = top.integer("image_height");
  if (top.has("camera_name")) (void)top.str("camera_name");
  const auto k = matrix<3, 3>(top, "camera_matrix");
  // A pinhole camera without skew: [fx 0 cx; 0 fy cy; 0 0 1].
  if (k(1) != 0.0 || k(3) != 0.0 || k(6) != 0.0 || k(7) != 0.0 || k(8) != 1.0)
    top.fail_at(top.node()["camera_matrix"], "camera_matrix", "expected [fx, 0, cx, 0, fy, cy, 0, 0, 1] (no skew)");
  c.fx = k(0);
  c.cx = k(2);
  c.fy = k(4);
  c.cy = k(5);
  const std::string model = top.str("distortion_model");
  if (model != "plumb_bob")
    top.fail_at(top.node()["distortion_model"], "distortion_model", "\"" + model + "\": only plumb_bob (k1, k2, p1, p2, k3) is read");
  const auto d = matrix<1, 5>(top, "distortion_coefficients");
  for (int i = 0; i < 5; ++i) c.distortion[static_cast<std::size_t>(i)] = d(i);
  // A monocular camera's rectification is the identity and its projection that of the rectified
  // image: colibri undistorts with the intrinsics above, so neither is used.
  if (top.has("rectification_matrix")) (void)matrix<3, 3>(top, "rectification_matrix");
  if (top.has("projection_matrix")) (void)matrix<3, 4>(top, "projection_matrix");
  top.done();
  if (const auto issue = c.validate()) throw InputError(file + ": camera." + issue->key + ": " + issue->why);
  return c;
}

}  // namespace colibri
