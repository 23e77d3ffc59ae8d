// Trajectory plots: the image is written and read back with the requested size, is not blank,
// and has the reference, estimate and error curves at the pixels PlotAxes maps their data to;
// the top view has equal scale; RPE plots; bad inputs; nice ticks.
#include "cairn/eval/plot.h"
#include "cairn/io/trajectory_io.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cairn/eval/metrics.h"

namespace cairn::eval {
namespace {

using factors::SE3d;

constexpr double kPi = 3.14159265358979323846;

// Reference: a circle of radius 2 m in the x-y plane over 20 s; estimate: the same with a
// lateral bump of up to 0.3 m between t = 8 s and t = 12 s.
void MakeTrajectories(io::Trajectory* ref, io::Trajectory* est) {
  for (int k = 0; k <= 200; ++k) {
    const double t = 100.0 + 0.1 * k;  // non-zero start: the plot uses t - t0
    const double a = 2 * kPi * k / 200.0;
    const Eigen::Vector3d p(2 * std::cos(a), 2 * std::sin(a), 0.5);
    const double bump = (t > 108 && t < 112) ? 0.3 * std::sin(kPi * (t - 108) / 4) : 0.0;
    ref->push_back({t, SE3d(Eigen::Quaterniond::Identity(), p)});
    est->push_back({t, SE3d(Eigen::Quaterniond::Identity(), p * (1 + bump / 2))});
  }
}

MetricResult Ape() {
  io::Trajectory ref, est;
  MakeTrajectories(&ref, &est);
  ApeOptions options;
  options.alignment.type = AlignmentType::kNone;
  return ComputeApe(ref, est, options);
}

// Whether a pixel within `radius` of `p` has (about) colour `c`.
bool HasColorNear(const cv::Mat& image, cv::Point2d p, const cv::Scalar& c, int radius = 2) {
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const int x = static_cast<int>(std::lround(p.x)) + dx;
      const int y = static_cast<int>(std::lround(p.y)) + dy;
      if (x < 0 || y < 0 || x >= image.cols || y >= image.rows) continue;
      const cv::Vec3b v = image.at<cv::Vec3b>(y, x);
      if (std::abs(v[0] - c[0]) + std::abs(v[1] - c[1]) + std::abs(v[2] - c[2]) < 40) return true;
    }
  }
  return false;
}

TEST(Plot, MetricResultHasPerPoseTimesAndPositions) {
  const MetricResult r = Ape();
  ASSERT_EQ(r.timestamps.size(), 201u);
  ASSERT_EQ(r.ref_positions.size(), 201u);
  ASSERT_EQ(r.est_positions.size(), 201u);
  EXPECT_DOUBLE_EQ(r.timestamps[0], 100.0);
  EXPECT_NEAR(r.ref_positions[50].y(), 2.0, 1e-12);
  EXPECT_NEAR((r.est_positions[100] - r.ref_positions[100]).norm(), r.errors[100], 1e-12);
}

TEST(Plot, WritesAPngWithCurvesWhereTheDataAre) {
  const MetricResult r = Ape();
  PlotOptions options;
  options.width = 1200;
  options.height = 520;
  options.title = "APE w.r.t. translation part";
  const TrajectoryPlot plot = RenderTrajectoryPlot(r, options);
  ASSERT_EQ(plot.image.type(), CV_8UC3);
  ASSERT_EQ(plot.image.size(), cv::Size(1200, 520));

  // Written and read back.
  const std::string path =
      (std::filesystem::temp_directory_path() / "cairn_plot_test.png").string();
  WriteTrajectoryPlot(path, r, options);
  const cv::Mat read = cv::imread(path, cv::IMREAD_COLOR);
  std::remove(path.c_str());
  ASSERT_FALSE(read.empty());
  EXPECT_EQ(read.size(), cv::Size(1200, 520));
  EXPECT_EQ(cv::norm(read, plot.image, cv::NORM_INF), 0.0);  // PNG is lossless

  // Not blank: a few percent of the pixels are drawn.
  cv::Mat gray;
  cv::cvtColor(plot.image, gray, cv::COLOR_BGR2GRAY);
  const double drawn = cv::countNonZero(gray < 250) / static_cast<double>(gray.total());
  EXPECT_GT(drawn, 0.02);
  EXPECT_LT(drawn, 0.5);

  // Panels side by side, inside the image.
  const cv::Rect all(0, 0, 1200, 520);
  EXPECT_EQ(plot.top_view.area & all, plot.top_view.area);
  EXPECT_EQ(plot.errors.area & all, plot.errors.area);
  EXPECT_LT(plot.top_view.area.x + plot.top_view.area.width, plot.errors.area.x);

  // Equal scale in the top view.
  const double sx = (plot.top_view.x_max - plot.top_view.x_min) / (plot.top_view.area.width - 1);
  const double sy = (plot.top_view.y_max - plot.top_view.y_min) / (plot.top_view.area.height - 1);
  EXPECT_NEAR(sx / sy, 1.0, 0.01);

  // Estimate where the bump is (reference hidden under it elsewhere), reference dashes along the
  // circle, error curve at (t - t0, e).
  int est_hits = 0, ref_hits = 0, err_hits = 0, bump_samples = 0;
  for (std::size_t k = 0; k < r.timestamps.size(); ++k) {
    const auto& e = r.est_positions[k];
    const auto& q = r.ref_positions[k];
    est_hits += HasColorNear(plot.image, plot.top_view.ToPixel(e.x(), e.y()), kPlotEstimateColor);
    if (r.errors[k] > 0.1) {
      ++bump_samples;
      ref_hits +=
          HasColorNear(plot.image, plot.top_view.ToPixel(q.x(), q.y()), kPlotReferenceColor, 5);
    }
    err_hits += HasColorNear(plot.image,
                             plot.errors.ToPixel(r.timestamps[k] - r.timestamps[0], r.errors[k]),
                             kPlotErrorColor);
  }
  EXPECT_GE(est_hits, 190);  // the legend box may hide a few
  ASSERT_GT(bump_samples, 10);
  EXPECT_GE(ref_hits, bump_samples * 0.6);  // dashed: gaps of 6 px
  EXPECT_GE(err_hits, 195);
  // Far from every curve: background.
  const cv::Point2d centre = plot.top_view.ToPixel(0.0, 0.0);
  EXPECT_FALSE(HasColorNear(plot.image, centre, kPlotEstimateColor, 4));
  EXPECT_FALSE(HasColorNear(plot.image, plot.errors.ToPixel(2.0, 0.25), kPlotErrorColor, 3));
  // The error axis starts at (about) 0 and covers the maximum.
  EXPECT_LE(plot.errors.y_min, 0.0);
  EXPECT_GE(plot.errors.y_max, r.statistics.max);
  EXPECT_NEAR(plot.errors.x_min, 0.0, 1e-9);
  EXPECT_NEAR(plot.errors.x_max, 20.0, 1e-9);
}

TEST(Plot, RpePlotsPerPair) {
  io::Trajectory ref, est;
  MakeTrajectories(&ref, &est);
  RpeOptions options;
  options.delta = 5;
  const MetricResult r = ComputeRpe(ref, est, options);
  ASSERT_FALSE(r.pairs.empty());
  PlotOptions plot_options;
  plot_options.error_label = "RPE [m]";
  plot_options.error_name = "RPE";
  const TrajectoryPlot plot = RenderTrajectoryPlot(r, plot_options);
  int hits = 0;
  for (std::size_t k = 0; k < r.errors.size(); ++k) {
    const double t = r.timestamps[r.pairs[k].first] - r.timestamps[0];
    hits += HasColorNear(plot.image, plot.errors.ToPixel(t, r.errors[k]), kPlotErrorColor);
  }
  EXPECT_GE(hits, static_cast<int>(r.errors.size()) - 1);
}

TEST(Plot, ChoosesTheTopViewPlane) {
  MetricResult r = Ape();
  EXPECT_EQ(RenderTrajectoryPlot(r).axes[0], 0);  // the circle lies in x-y
  EXPECT_EQ(RenderTrajectoryPlot(r).axes[1], 1);
  for (auto* positions : {&r.ref_positions, &r.est_positions}) {
    for (auto& p : *positions) p = Eigen::Vector3d(p.x(), 0.5, p.y());  // KITTI-like: x-z
  }
  const TrajectoryPlot xz = RenderTrajectoryPlot(r);
  EXPECT_EQ(xz.axes[0], 0);
  EXPECT_EQ(xz.axes[1], 2);
  PlotOptions yz;
  yz.plane = "yz";
  EXPECT_EQ(RenderTrajectoryPlot(r, yz).axes[0], 1);
  yz.plane = "ab";
  EXPECT_THROW(RenderTrajectoryPlot(r, yz), std::invalid_argument);
}

TEST(Plot, RejectsBadInput) {
  MetricResult empty;
  EXPECT_THROW(RenderTrajectoryPlot(empty), std::invalid_argument);
  MetricResult r = Ape();
  r.est_positions.pop_back();
  EXPECT_THROW(RenderTrajectoryPlot(r), std::invalid_argument);
  PlotOptions small;
  small.width = 100;
  EXPECT_THAT([&] { RenderTrajectoryPlot(Ape(), small); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("width")));
  EXPECT_THAT([] { WriteTrajectoryPlot("/nonexistent/dir/plot.png", Ape()); },
              ::testing::ThrowsMessage<std::invalid_argument>(
                  ::testing::HasSubstr("/nonexistent/dir/plot.png")));
  // A single pose still plots (a dot).
  io::Trajectory one = {{0.0, SE3d()}};
  ApeOptions none;
  none.alignment.type = AlignmentType::kNone;
  EXPECT_NO_THROW(RenderTrajectoryPlot(ComputeApe(one, one, none)));
}

TEST(Plot, NiceTicks) {
  EXPECT_EQ(NiceTicks(0.0, 10.0), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  const std::vector<double> t = NiceTicks(-0.13, 0.42);
  ASSERT_GE(t.size(), 4u);
  EXPECT_NEAR(t[1] - t[0], 0.1, 1e-12);
  EXPECT_GE(t.front(), -0.13);
  EXPECT_LE(t.back(), 0.42 + 1e-12);
}

}  // namespace
}  // namespace cairn::eval
