// platform/eval/svg_plot.hpp: one SVG picture of a run: walls, true poles, truth path, estimated
// path, estimated map (with 3-sigma covariance ellipses when given).
// World coordinates in metres; y points up in the picture. Host tooling.
#pragma once

#include <string>
#include <vector>

#include "eval/score.hpp"

namespace poleslam::eval {

struct PlotSegment {
  Point2 a, b;
  bool reflective = false;  ///< drawn in the pole colour (a reflective strip)
};

struct PlotData {
  std::string title;
  std::vector<PlotSegment> walls;
  std::vector<TrueLandmark> true_landmarks;
  std::vector<Point2> truth_path;
  std::vector<Point2> estimated_path;
  std::vector<EstLandmark> estimated_map;
  double pole_radius_m = 0.025;  ///< drawn enlarged so poles stay visible
  double ellipse_sigma = 3.0;    ///< covariance ellipses at this many sigma
  /// Ellipses drawn this many times larger than to scale (centimetre ellipses are sub-pixel in
  /// a 20 m hall); the legend says so when != 1.
  double ellipse_magnify = 1.0;
  int width_px = 1000;
};

/// The SVG text (a complete document).
std::string render_svg(const PlotData& data);
/// Writes render_svg() to `path`. @return false with *error naming the file.
bool write_svg(const std::string& path, const PlotData& data, std::string* error);

}  // namespace poleslam::eval
