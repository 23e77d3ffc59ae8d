#include "cairn/eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace cairn::eval {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickFontScale = 0.42;
constexpr double kLabelFontScale = 0.5;
constexpr double kTitleFontScale = 0.62;
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(228, 228, 228);

double TickStep(double lo, double hi, int target) {
  const double span = std::max(hi - lo, 1e-12);
  const double raw = span / std::max(target, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw) return m * mag;
  }
  return 10.0 * mag;
}

std::string FormatTick(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(value) < step * 1e-6) value = 0.0;  // no "-0"
  char text[32];
  std::snprintf(text, sizeof(text), "%.*f", std::min(decimals, 6), value);
  return text;
}

void PutText(cv::Mat* image, const std::string& text, cv::Point anchor, double scale,
             const cv::Scalar& color, double align_x, double align_y, int thickness = 1) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  const cv::Point origin(static_cast<int>(anchor.x - align_x * size.width),
                         static_cast<int>(anchor.y + (1.0 - align_y) * size.height));
  cv::putText(*image, text, origin, kFont, scale, color, thickness, cv::LINE_AA);
}

// Text rotated 90 degrees counter-clockwise, centred at `centre`.
void PutVerticalText(cv::Mat* image, const std::string& text, cv::Point centre, double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  cv::Mat patch(size.height + baseline + 4, size.width + 4, CV_8UC3, cv::Scalar::all(255));
  cv::putText(patch, text, cv::Point(2, size.height + 2), kFont, scale, kBlack, 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(patch, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect roi(centre.x - rotated.cols / 2, centre.y - rotated.rows / 2, rotated.cols,
               rotated.rows);
  roi &= cv::Rect(0, 0, image->cols, image->rows);
  if (roi.area() > 0) {
    rotated(cv::Rect(0, 0, roi.width, roi.height)).copyTo((*image)(roi));
  }
}

void DashedLine(cv::Mat* image, cv::Point2d a, cv::Point2d b, const cv::Scalar& color,
                int thickness, double dash = 8.0, double gap = 5.0) {
  const double length = cv::norm(b - a);
  if (length < 1e-9) return;
  const cv::Point2d dir = (b - a) / length;
  for (double s = 0.0; s < length; s += dash + gap) {
    const double e = std::min(s + dash, length);
    cv::line(*image, a + dir * s, a + dir * e, color, thickness, cv::LINE_AA);
  }
}

// A polyline of data points through `axes`, clipped to its area; `dashed` keeps a running dash
// pattern along the whole curve.
void DrawCurve(cv::Mat* image, const PlotAxes& axes, const std::vector<cv::Point2d>& data,
               const cv::Scalar& color, int thickness, bool dashed) {
  cv::Mat layer = (*image)(axes.area);
  const cv::Point2d offset(axes.area.x, axes.area.y);
  double phase = 0.0;
  const double dash = 9.0, gap = 6.0;
  for (std::size_t k = 1; k < data.size(); ++k) {
    const cv::Point2d a = axes.ToPixel(data[k - 1].x, data[k - 1].y) - offset;
    const cv::Point2d b = axes.ToPixel(data[k].x, data[k].y) - offset;
    if (!dashed) {
      cv::line(layer, a, b, color, thickness, cv::LINE_AA);
      continue;
    }
    const double length = cv::norm(b - a);
    if (length < 1e-9) continue;
    const cv::Point2d dir = (b - a) / length;
    double s = 0.0;
    while (s < length) {
      const double period_pos = std::fmod(phase + s, dash + gap);
      const double step = period_pos < dash ? dash - period_pos : dash + gap - period_pos;
      const double e = std::min(s + step, length);
      if (period_pos < dash)
        cv::line(layer, a + dir * s, a + dir * e, color, thickness, cv::LINE_AA);
      s = e;
    }
    phase = std::fmod(phase + length, dash + gap);
  }
  if (data.size() == 1) {
    cv::circle(layer, axes.ToPixel(data[0].x, data[0].y) - offset, thickness + 1, color, cv::FILLED,
               cv::LINE_AA);
  }
}

// Frame, grid, ticks, tick labels and axis labels of a panel.
void DrawAxes(cv::Mat* image, const PlotAxes& axes, const std::string& x_label,
              const std::string& y_label, const std::string& title) {
  const cv::Rect& r = axes.area;
  const std::vector<double> xs = NiceTicks(axes.x_min, axes.x_max);
  const std::vector<double> ys = NiceTicks(axes.y_min, axes.y_max);
  const double x_step = xs.size() > 1 ? xs[1] - xs[0] : 1.0;
  const double y_step = ys.size() > 1 ? ys[1] - ys[0] : 1.0;
  for (double x : xs) {
    const int px = static_cast<int>(std::lround(axes.ToPixel(x, axes.y_min).x));
    cv::line(*image, {px, r.y}, {px, r.y + r.height - 1}, kGrid, 1);
    cv::line(*image, {px, r.y + r.height}, {px, r.y + r.height + 5}, kBlack, 1);
    PutText(image, FormatTick(x, x_step), {px, r.y + r.height + 9}, kTickFontScale, kBlack, 0.5,
            0.0);
  }
  int widest = 0;
  for (double y : ys) {
    const int py = static_cast<int>(std::lround(axes.ToPixel(axes.x_min, y).y));
    cv::line(*image, {r.x, py}, {r.x + r.width - 1, py}, kGrid, 1);
    cv::line(*image, {r.x - 6, py}, {r.x - 1, py}, kBlack, 1);
    const std::string label = FormatTick(y, y_step);
    int baseline = 0;
    widest = std::max(widest, cv::getTextSize(label, kFont, kTickFontScale, 1, &baseline).width);
    PutText(image, label, {r.x - 9, py}, kTickFontScale, kBlack, 1.0, 0.5);
  }
  cv::rectangle(*image, cv::Rect(r.x - 1, r.y - 1, r.width + 2, r.height + 2), kBlack, 1);
  PutText(image, x_label, {r.x + r.width / 2, r.y + r.height + 30}, kLabelFontScale, kBlack, 0.5,
          0.0);
  PutVerticalText(image, y_label, {r.x - widest - 24, r.y + r.height / 2}, kLabelFontScale);
  PutText(image, title, {r.x + r.width / 2, r.y - 12}, kLabelFontScale, kBlack, 0.5, 1.0);
}

struct LegendEntry {
  std::string label;
  cv::Scalar color;
  bool dashed;
};

// A boxed legend in the top-right corner of the panel.
void DrawLegend(cv::Mat* image, const PlotAxes& axes, const std::vector<LegendEntry>& entries) {
  int baseline = 0, text_width = 0;
  const int row = 20;
  for (const auto& e : entries) {
    text_width =
        std::max(text_width, cv::getTextSize(e.label, kFont, kTickFontScale, 1, &baseline).width);
  }
  const int w = text_width + 52, h = row * static_cast<int>(entries.size()) + 8;
  const cv::Rect box(axes.area.x + axes.area.width - w - 8, axes.area.y + 8, w, h);
  cv::rectangle(*image, box, cv::Scalar::all(255), cv::FILLED);
  cv::rectangle(*image, box, cv::Scalar::all(150), 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = box.y + 4 + row * static_cast<int>(i) + row / 2;
    const cv::Point2d a(box.x + 8, y), b(box.x + 36, y);
    if (entries[i].dashed) {
      DashedLine(image, a, b, entries[i].color, 2, 7.0, 4.0);
    } else {
      cv::line(*image, a, b, entries[i].color, 2, cv::LINE_AA);
    }
    PutText(image, entries[i].label, {box.x + 44, y}, kTickFontScale, kBlack, 0.0, 0.5);
  }
}

// Data range [lo, hi] of `values`, padded by `pad` of the span (a unit span around a constant).
std::pair<double, double> Range(const std::vector<double>& values, double pad) {
  double lo = *std::min_element(values.begin(), values.end());
  double hi = *std::max_element(values.begin(), values.end());
  double span = hi - lo;
  if (span < 1e-9) {
    span = std::max(1.0, std::abs(lo)) * 0.1;
    lo -= span / 2;
    hi += span / 2;
  }
  return {lo - pad * span, hi + pad * span};
}

}  // namespace

void PlotOptions::Check() const {
  if (width < 400) throw std::invalid_argument("PlotOptions::width must be >= 400");
  if (height < 240) throw std::invalid_argument("PlotOptions::height must be >= 240");
  if (plane != "auto" && plane != "xy" && plane != "xz" && plane != "yz") {
    throw std::invalid_argument("PlotOptions::plane must be auto, xy, xz or yz, got '" + plane +
                                "'");
  }
}

cv::Point2d PlotAxes::ToPixel(double x, double y) const {
  const double u = (x - x_min) / (x_max - x_min);
  const double v = (y - y_min) / (y_max - y_min);
  return {area.x + u * (area.width - 1), area.y + (1.0 - v) * (area.height - 1)};
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  const double step = TickStep(lo, hi, target);
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) {
    ticks.push_back(t);
  }
  return ticks;
}

TrajectoryPlot RenderTrajectoryPlot(const MetricResult& result, const PlotOptions& options) {
  options.Check();
  const std::size_t n = result.timestamps.size();
  if (n == 0 || result.errors.empty()) {
    throw std::invalid_argument("RenderTrajectoryPlot: the result has no poses to plot");
  }
  if (result.ref_positions.size() != n || result.est_positions.size() != n) {
    throw std::invalid_argument(
        "RenderTrajectoryPlot: timestamps, ref_positions and est_positions differ in size");
  }
  const bool per_pair = !result.pairs.empty();
  if (per_pair ? result.pairs.size() != result.errors.size() : result.errors.size() != n) {
    throw std::invalid_argument("RenderTrajectoryPlot: one error per pose (APE) or pair (RPE)");
  }

  TrajectoryPlot plot;
  plot.image = cv::Mat(options.height, options.width, CV_8UC3, cv::Scalar::all(255));
  cv::Mat* image = &plot.image;
  const int top = options.title.empty() ? 40 : 66, bottom = 58, left = 78, right = 22;
  const int half = options.width / 2;
  plot.top_view.area = cv::Rect(left, top, half - left - right, options.height - top - bottom);
  plot.errors.area = cv::Rect(half + left, top, options.width - half - left - right,
                              options.height - top - bottom);
  if (!options.title.empty()) {
    PutText(image, options.title, {options.width / 2, 14}, kTitleFontScale, kBlack, 0.5, 0.0);
  }

  // Top view plane.
  if (options.plane == "auto") {
    Eigen::Vector3d lo = result.ref_positions[0], hi = lo;
    for (const auto& p : result.ref_positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3d extent = hi - lo;
    int smallest = 2;
    for (int i = 1; i >= 0; --i) {
      if (extent[i] < extent[smallest]) smallest = i;
    }
    plot.axes[0] = smallest == 0 ? 1 : 0;
    plot.axes[1] = smallest == 2 ? 1 : 2;
  } else {
    plot.axes[0] = options.plane[0] - 'x';
    plot.axes[1] = options.plane[1] - 'x';
  }
  const int ax = plot.axes[0], ay = plot.axes[1];
  const std::string names[3] = {"x", "y", "z"};

  // Top view, equal scale.
  std::vector<double> xs, ys;
  for (std::size_t k = 0; k < n; ++k) {
    xs.push_back(result.ref_positions[k][ax]);
    xs.push_back(result.est_positions[k][ax]);
    ys.push_back(result.ref_positions[k][ay]);
    ys.push_back(result.est_positions[k][ay]);
  }
  auto [x0, x1] = Range(xs, 0.05);
  auto [y0, y1] = Range(ys, 0.05);
  const double metres_per_px =
      std::max((x1 - x0) / plot.top_view.area.width, (y1 - y0) / plot.top_view.area.height);
  const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  plot.top_view.x_min = cx - metres_per_px * plot.top_view.area.width / 2;
  plot.top_view.x_max = cx + metres_per_px * plot.top_view.area.width / 2;
  plot.top_view.y_min = cy - metres_per_px * plot.top_view.area.height / 2;
  plot.top_view.y_max = cy + metres_per_px * plot.top_view.area.height / 2;
  DrawAxes(image, plot.top_view, names[ax] + " [m]", names[ay] + " [m]",
           "top view (" + names[ax] + "-" + names[ay] + ")");
  std::vector<cv::Point2d> ref_xy, est_xy;
  for (std::size_t k = 0; k < n; ++k) {
    ref_xy.emplace_back(result.ref_positions[k][ax], result.ref_positions[k][ay]);
    est_xy.emplace_back(result.est_positions[k][ax], result.est_positions[k][ay]);
  }
  DrawCurve(image, plot.top_view, ref_xy, kPlotReferenceColor, 2, true);
  DrawCurve(image, plot.top_view, est_xy, kPlotEstimateColor, 2, false);
  DrawLegend(image, plot.top_view,
             {{"reference", kPlotReferenceColor, true}, {"estimate", kPlotEstimateColor, false}});

  // Error over time.
  const double t0 = result.timestamps.front();
  std::vector<cv::Point2d> curve;
  for (std::size_t k = 0; k < result.errors.size(); ++k) {
    const std::size_t pose = per_pair ? result.pairs[k].first : k;
    curve.emplace_back(result.timestamps[pose] - t0, result.errors[k]);
  }
  std::vector<double> ts, es;
  for (const auto& p : curve) {
    ts.push_back(p.x);
    es.push_back(p.y);
  }
  es.push_back(0.0);  // errors are >= 0: start the axis at 0
  auto [tmin, tmax] = Range(ts, 0.0);
  auto [emin, emax] = Range(es, 0.06);
  plot.errors.x_min = tmin;
  plot.errors.x_max = tmax;
  plot.errors.y_min = std::max(emin, 0.0 - 0.02 * (emax - emin));
  plot.errors.y_max = emax;
  DrawAxes(image, plot.errors, "t - t0 [s]", options.error_label, "error over time");
  const Statistics& s = result.statistics;
  DrawCurve(image, plot.errors, {{tmin, s.rmse}, {tmax, s.rmse}}, kPlotRmseColor, 1, false);
  DrawCurve(image, plot.errors, {{tmin, s.mean}, {tmax, s.mean}}, kPlotMeanColor, 1, true);
  DrawCurve(image, plot.errors, curve, kPlotErrorColor, 2, false);
  char rmse[64], mean[64];
  std::snprintf(rmse, sizeof(rmse), "rmse %.4g", s.rmse);
  std::snprintf(mean, sizeof(mean), "mean %.4g", s.mean);
  DrawLegend(image, plot.errors,
             {{options.error_name, kPlotErrorColor, false},
              {rmse, kPlotRmseColor, false},
              {mean, kPlotMeanColor, true}});
  return plot;
}

void WriteTrajectoryPlot(const std::string& path, const MetricResult& result,
                         const PlotOptions& options) {
  const TrajectoryPlot plot = RenderTrajectoryPlot(result, options);
  bool ok = false;
  try {
    ok = cv::imwrite(path, plot.image);
  } catch (const cv::Exception& e) {
    throw std::invalid_argument(path + ": cannot write the plot: " + e.what());
  }
  if (!ok) throw std::invalid_argument(path + ": cannot write the plot");
}

}  // namespace cairn::eval
