// Trajectory evaluation plots (`cairn eval ate|rpe ... --plot out.png`), drawn with OpenCV: one
// image with two panels side by side.
//
//  Left, "top view": the positions of the reference (dark grey, dashed) and of the estimate
//  (blue; as MetricResult holds it, i.e. after the metric's alignment) projected on a coordinate
//  plane (PlotOptions::plane; "auto" takes the two axes along which the reference extends most:
//  x-y for EuRoC/TUM, x-z for KITTI's camera frames), metres, equal scale on both axes (the data
//  range, padded by 5 %, is widened along one axis to the panel's aspect ratio).
//  Right, "error over time": the per-pose APE (or per-pair RPE, plotted at the time of the
//  pair's first pose) in red against t - t_0 (seconds since the first matched reference
//  timestamp), with the RMSE (orange) and mean (green, dashed) as horizontal lines.
// Both panels have a frame, ticks at 1/2/5 x 10^k steps with labels, axis labels, a title and a
// legend. Data are mapped to pixels by PlotAxes::ToPixel (exposed so tests can find the curves).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cairn/eval/metrics.h"

namespace cairn::eval {

struct PlotOptions {
  int width = 1400;                     // image width in pixels (two panels), >= 400
  int height = 620;                     // image height in pixels, >= 240
  std::string title;                    // figure title (top centre); empty for none
  std::string error_label = "APE [m]";  // y-axis label of the error panel
  std::string error_name = "APE";       // legend name of the error curve
  std::string plane = "auto";           // top-view plane: "auto", "xy", "xz" or "yz"
  void Check() const;                   // throws std::invalid_argument naming the field
};

// One panel's plotting area and data range.
struct PlotAxes {
  cv::Rect area;  // plotting area in image pixels (inside the frame)
  double x_min = 0.0, x_max = 1.0, y_min = 0.0, y_max = 1.0;
  // Data -> pixel coordinates (y up in the data, down in the image).
  cv::Point2d ToPixel(double x, double y) const;
};

struct TrajectoryPlot {
  cv::Mat image;         // CV_8UC3 (BGR), options.width x options.height, white background
  PlotAxes top_view;     // left panel (metres along axes[0], axes[1])
  int axes[2] = {0, 1};  // coordinate indices (0 = x, 1 = y, 2 = z) of the top view
  PlotAxes errors;       // right panel (t - t_0 in seconds, error)
};

// Colours (BGR) of the curves, for tests and legends.
inline const cv::Scalar kPlotReferenceColor(70, 70, 70);
inline const cv::Scalar kPlotEstimateColor(200, 110, 20);
inline const cv::Scalar kPlotErrorColor(40, 40, 220);
inline const cv::Scalar kPlotRmseColor(0, 140, 255);
inline const cv::Scalar kPlotMeanColor(60, 160, 60);

// Renders `result` (ComputeApe or ComputeRpe with timestamps and positions filled). Throws
// std::invalid_argument when the result has no poses, or its per-pose vectors disagree in size.
TrajectoryPlot RenderTrajectoryPlot(const MetricResult& result, const PlotOptions& options = {});

// Renders and writes a PNG (any format cv::imwrite knows from the extension). Throws
// std::invalid_argument naming `path` when it cannot be written.
void WriteTrajectoryPlot(const std::string& path, const MetricResult& result,
                         const PlotOptions& options = {});

// "Nice" tick positions covering [lo, hi]: multiples of a 1/2/5 x 10^k step, about `target`
// of them (for tests).
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

}  // namespace cairn::eval
