// A printable drawing of the visual mark, to scale, from the `marker` section.
#include "colibri/apps/marker_svg.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

namespace colibri::apps {
namespace {
std::string mm(double metres) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", metres * 1000.0);
  return b;
}
}  // namespace

std::string marker_svg(const MarkerParams& m) {
  // Page: the blobs' extent plus a 10 mm margin, in millimetres so that it prints to scale (the
  // default mark fits A3 landscape).
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const auto& p : m.points_m) {
    x0 = std::min(x0, p(0) - m.blob_radius);
    x1 = std::max(x1, p(0) + m.blob_radius);
    y0 = std::min(y0, p(1) - m.blob_radius);
    y1 = std::max(y1, p(1) + m.blob_radius);
  }
  const double margin = 0.01;
  const double w = x1 - x0 + 2 * margin, h = y1 - y0 + 2 * margin;
  // Mark frame: x right, y up; SVG: x right, y down.
  auto X = [&](double x) { return mm(x - x0 + margin); };
  auto Y = [&](double y) { return mm(y1 - y + margin); };
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + mm(w) + "mm\" height=\"" + mm(h) +
       "mm\" viewBox=\"0 0 " + mm(w) + " " + mm(h) + "\">\n";
  s += "  <title>colibri visual mark: print at 100 % (no scaling); blob centres as in the parameter file</title>\n";
  s += "  <rect x=\"0\" y=\"0\" width=\"" + mm(w) + "\" height=\"" + mm(h) + "\" fill=\"white\" stroke=\"#bbbbbb\" stroke-width=\"0.3\"/>\n";
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& p = m.points_m[i];
    s += "  <circle cx=\"" + X(p(0)) + "\" cy=\"" + Y(p(1)) + "\" r=\"" + mm(m.blob_radius) + "\" fill=\"#ff6e00\"/>\n";
    s += "  <path d=\"M " + mm(p(0) - x0 + margin - 0.004) + " " + Y(p(1)) + " h 8 M " + X(p(0)) + " " +
         mm(y1 - p(1) + margin - 0.004) + " v 8\" stroke=\"black\" stroke-width=\"0.2\"/>\n";
    s += "  <text x=\"" + mm(p(0) - x0 + margin + m.blob_radius + 0.003) + "\" y=\"" + Y(p(1)) +
         "\" font-family=\"sans-serif\" font-size=\"5\">" + std::to_string(i) + "</text>\n";
  }
  // The origin of the mark's frame and its axes (20 mm each).
  s += "  <path d=\"M " + X(0) + " " + Y(0) + " h 20 M " + X(0) + " " + Y(0) +
       " v -20\" stroke=\"#1f77b4\" stroke-width=\"0.4\" fill=\"none\"/>\n";
  s += "  <text x=\"" + mm(-x0 + margin + 0.021) + "\" y=\"" + Y(0) + "\" font-family=\"sans-serif\" font-size=\"4\" fill=\"#1f77b4\">x_m</text>\n";
  s += "  <text x=\"" + X(0) + "\" y=\"" + mm(y1 + margin - 0.022) + "\" font-family=\"sans-serif\" font-size=\"4\" fill=\"#1f77b4\">y_m</text>\n";
  // A 100 mm scale bar to check the print, inside the mark's bounding box, 3 cm below its origin.
  s += "  <path d=\"M " + X(-0.05) + " " + Y(-0.03) + " h 100\" stroke=\"black\" stroke-width=\"0.6\"/>\n";
  s += "  <text x=\"" + X(-0.05) + "\" y=\"" + Y(-0.038) +
       "\" font-family=\"sans-serif\" font-size=\"4\">100 mm: check this length after printing</text>\n";
  s += "</svg>\n";
  return s;
}

}  // namespace colibri::apps
