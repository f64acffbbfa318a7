// SVG plot of a run. Coordinates are flipped (SVG y grows downwards) and scaled to width_px.
#include "eval/svg_plot.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "units/angle.hpp"

namespace poleslam::eval {
namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

struct Box {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0;
  double x1 = -std::numeric_limits<double>::infinity(), y1 = x1;
  void add(double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  }
  bool empty() const { return !(x1 >= x0 && y1 >= y0); }
};

}  // namespace

std::string render_svg(const PlotData& d) {
  Box box;
  for (const PlotSegment& w : d.walls) {
    box.add(w.a.x_m, w.a.y_m);
    box.add(w.b.x_m, w.b.y_m);
  }
  for (const TrueLandmark& l : d.true_landmarks) box.add(l.x_m, l.y_m);
  for (const Point2& p : d.truth_path) box.add(p.x_m, p.y_m);
  for (const Point2& p : d.estimated_path) box.add(p.x_m, p.y_m);
  for (const EstLandmark& l : d.estimated_map) box.add(l.x_m, l.y_m);
  if (box.empty()) box = Box{0, 0, 1, 1};
  const double margin = 0.05 * std::max({box.x1 - box.x0, box.y1 - box.y0, 1.0});
  box.x0 -= margin;
  box.y0 -= margin;
  box.x1 += margin;
  box.y1 += margin;
  const int width = std::max(100, d.width_px);
  const double scale = width / (box.x1 - box.x0);
  const int title_px = d.title.empty() ? 0 : 30;
  const int height = static_cast<int>(std::ceil((box.y1 - box.y0) * scale)) + title_px;
  auto X = [&](double x) { return (x - box.x0) * scale; };
  auto Y = [&](double y) { return title_px + (box.y1 - y) * scale; };
  char b[512];
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  std::snprintf(b, sizeof b,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" "
                "viewBox=\"0 0 %d %d\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
                width, height, width, height);
  o << b;
  if (!d.title.empty())
    o << "<text x=\"10\" y=\"20\" font-family=\"sans-serif\" font-size=\"16\">" << esc(d.title)
      << "</text>\n";
  // 1 m grid for scale.
  o << "<g stroke=\"#eeeeee\" stroke-width=\"1\">\n";
  for (double gx = std::ceil(box.x0); gx <= box.x1; gx += 1.0) {
    std::snprintf(b, sizeof b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n", X(gx),
                  Y(box.y0), X(gx), Y(box.y1));
    o << b;
  }
  for (double gy = std::ceil(box.y0); gy <= box.y1; gy += 1.0) {
    std::snprintf(b, sizeof b, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\"/>\n",
                  X(box.x0), Y(gy), X(box.x1), Y(gy));
    o << b;
  }
  o << "</g>\n<g id=\"walls\" stroke-linecap=\"round\">\n";
  for (const PlotSegment& w : d.walls) {
    std::snprintf(b, sizeof b,
                  "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"%s\" "
                  "stroke-width=\"%d\"/>\n",
                  X(w.a.x_m), Y(w.a.y_m), X(w.b.x_m), Y(w.b.y_m),
                  w.reflective ? "#e69f00" : "#333333", w.reflective ? 4 : 3);
    o << b;
  }
  o << "</g>\n";
  auto polyline = [&](const std::vector<Point2>& pts, const char* id, const char* colour,
                      const char* dash) {
    if (pts.empty()) return;
    o << "<polyline id=\"" << id << "\" fill=\"none\" stroke=\"" << colour
      << "\" stroke-width=\"1.5\"" << dash << " points=\"";
    // A vertex less than a pixel from the last one drawn adds nothing visible (the line is 1.5 px
    // wide): skipped (the last vertex is always drawn), so the path of a long real log (MRCLAM:
    // 80,000 truth poses) does not make a file of megabytes.
    double last_x = 0.0;
    double last_y = 0.0;
    bool any = false;
    for (size_t i = 0; i < pts.size(); ++i) {
      const Point2& p = pts[i];
      if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m)) continue;
      const double px = X(p.x_m);
      const double py = Y(p.y_m);
      const bool last = i + 1 == pts.size();
      if (any && !last && (px - last_x) * (px - last_x) + (py - last_y) * (py - last_y) < 1.0)
        continue;
      std::snprintf(b, sizeof b, "%.2f,%.2f ", px, py);
      o << b;
      last_x = px;
      last_y = py;
      any = true;
    }
    o << "\"/>\n";
  };
  polyline(d.truth_path, "truth_path", "#0072b2", "");
  polyline(d.estimated_path, "estimated_path", "#d55e00", " stroke-dasharray=\"4,3\"");
  const double pole_px = std::max(3.0, d.pole_radius_m * scale * 2.0);
  o << "<g id=\"true_poles\" fill=\"none\" stroke=\"#009e73\" stroke-width=\"2\">\n";
  for (const TrueLandmark& l : d.true_landmarks) {
    std::snprintf(b, sizeof b,
                  "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.1f\"><title>pole %d</title></circle>\n",
                  X(l.x_m), Y(l.y_m), pole_px, l.id);
    o << b;
  }
  o << "</g>\n<g id=\"estimated_map\" stroke=\"#cc0000\" stroke-width=\"1.5\" fill=\"none\">\n";
  for (const EstLandmark& l : d.estimated_map) {
    if (!std::isfinite(l.x_m) || !std::isfinite(l.y_m)) continue;
    const double cx = X(l.x_m), cy = Y(l.y_m), r = 0.6 * pole_px;
    std::snprintf(b, sizeof b, "<path d=\"M %.2f %.2f L %.2f %.2f M %.2f %.2f L %.2f %.2f\"/>\n",
                  cx - r, cy - r, cx + r, cy + r, cx - r, cy + r, cx + r, cy - r);
    o << b;
    // Covariance ellipse: eigen-decomposition of the symmetric 2x2 matrix.
    const double a = l.cov_xx, c = l.cov_yy, bxy = l.cov_xy;
    if (std::isfinite(a) && std::isfinite(c) && std::isfinite(bxy) && (a > 0.0 || c > 0.0)) {
      const double tr = 0.5 * (a + c);
      const double disc = std::sqrt(std::max(0.0, 0.25 * (a - c) * (a - c) + bxy * bxy));
      const double l1 = std::max(0.0, tr + disc), l2 = std::max(0.0, tr - disc);
      const double ang = 0.5 * std::atan2(2.0 * bxy, a - c);  // major axis in world frame
      const double mag = d.ellipse_magnify > 0.0 ? d.ellipse_magnify : 1.0;
      const double rx = mag * d.ellipse_sigma * std::sqrt(l1) * scale;
      const double ry = mag * d.ellipse_sigma * std::sqrt(l2) * scale;
      // SVG's y is flipped, so the rotation is negated.
      std::snprintf(b, sizeof b,
                    "<ellipse cx=\"%.2f\" cy=\"%.2f\" rx=\"%.3f\" ry=\"%.3f\" "
                    "transform=\"rotate(%.3f %.2f %.2f)\" stroke-opacity=\"0.6\"/>\n",
                    cx, cy, std::max(rx, 0.5), std::max(ry, 0.5), -ang * units::kRadToDeg, cx, cy);
      o << b;
    }
  }
  o << "</g>\n";
  // Legend.
  const int ly = title_px + 14;
  char mag_text[48] = "";
  if (d.ellipse_magnify > 0.0 && d.ellipse_magnify != 1.0)
    std::snprintf(mag_text, sizeof mag_text, ", ellipses x%g", d.ellipse_magnify);
  std::snprintf(
      b, sizeof b,
      "<g font-family=\"sans-serif\" font-size=\"12\">"
      "<text x=\"%d\" y=\"%d\" fill=\"#0072b2\">truth path</text>"
      "<text x=\"%d\" y=\"%d\" fill=\"#d55e00\">estimated path</text>"
      "<text x=\"%d\" y=\"%d\" fill=\"#009e73\">true poles</text>"
      "<text x=\"%d\" y=\"%d\" fill=\"#cc0000\">estimated map (%.0f sigma%s)</text></g>\n",
      width - 230, ly, width - 230, ly + 14, width - 230, ly + 28, width - 230, ly + 42,
      d.ellipse_sigma, mag_text);
  o << b << "</svg>\n";
  return o.str();
}

bool write_svg(const std::string& path, const PlotData& data, std::string* error) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) {
    if (error) *error = path + ": cannot write plot: " + std::strerror(errno);
    return false;
  }
  const std::string s = render_svg(data);
  f.write(s.data(), static_cast<std::streamsize>(s.size()));
  f.close();
  if (!f) {
    if (error) *error = path + ": write error";
    return false;
  }
  return true;
}

}  // namespace poleslam::eval
