// A printable, to-scale SVG drawing of the visual mark (docs/marker.md).
#pragma once

#include <string>

#include "colibri/core/params.hpp"

namespace colibri::apps {

/// SVG text in millimetres: the four blobs with their numbers and centre crosses, the mark's frame
/// axes and a 100 mm scale bar.
std::string marker_svg(const MarkerParams& m);

}  // namespace colibri::apps
