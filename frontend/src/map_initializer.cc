#include "cairn/frontend/map_initializer.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opengv/relative_pose/CentralRelativeAdapter.hpp>
#include <opengv/sac/Ransac.hpp>
#include <opengv/sac_problems/relative_pose/CentralRelativePoseSacProblem.hpp>

#include "cairn/frontend/triangulation.h"

namespace cairn::frontend {

void MapInitializerOptions::Check() const {
  if (!(sigma > 0)) throw std::invalid_argument("initializer.sigma must be > 0");
  if (ransac_iterations < 1)
    throw std::invalid_argument("initializer.ransac_iterations must be >= 1");
  if (!(homography_ratio > 0 && homography_ratio < 1)) {
    throw std::invalid_argument("initializer.homography_ratio must be in (0, 1)");
  }
  if (min_triangulated < 5)
    throw std::invalid_argument("initializer.min_triangulated must be >= 5");
  if (!(min_parallax_degrees > 0)) {
    throw std::invalid_argument("initializer.min_parallax_degrees must be > 0");
  }
}

namespace {

constexpr double kChi2One = 3.841;
constexpr double kChi2Two = 5.991;

struct Candidate {
  factors::SE3d cam1_from_cam2;
  std::vector<std::optional<Eigen::Vector3d>> points;  // in cam1
  int good = 0;
  double parallax_degrees = 0.0;
};

// Triangulates every inlier with cam1 = identity and cam2 = cam1_from_cam2.
Candidate Evaluate(const factors::SE3d& cam1_from_cam2, const std::vector<Eigen::Vector3d>& f1,
                   const std::vector<Eigen::Vector3d>& f2, const std::vector<bool>& inlier,
                   double max_angle) {
  Candidate c;
  c.cam1_from_cam2 = cam1_from_cam2;
  c.points.assign(f1.size(), std::nullopt);
  std::vector<double> parallaxes;
  const factors::SE3d identity;
  const Eigen::Vector3d& c2 = cam1_from_cam2.translation();
  for (std::size_t i = 0; i < f1.size(); ++i) {
    if (!inlier[i]) continue;
    const std::optional<Eigen::Vector3d> p = TriangulateDlt(identity, f1[i], cam1_from_cam2, f2[i]);
    if (!p) continue;
    const Eigen::Vector3d p2 = cam1_from_cam2.Inverse() * *p;
    if (p->z() <= 0 || p2.z() <= 0) continue;
    if (AngularError(identity, f1[i], *p) > max_angle) continue;
    if (AngularError(cam1_from_cam2, f2[i], *p) > max_angle) continue;
    const double cos_parallax = ParallaxCosine(*p, Eigen::Vector3d::Zero(), c2);
    parallaxes.push_back(std::acos(cos_parallax) * 180.0 / M_PI);
    c.points[i] = *p;
    ++c.good;
  }
  if (!parallaxes.empty()) {
    std::nth_element(parallaxes.begin(), parallaxes.begin() + parallaxes.size() / 2,
                     parallaxes.end());
    c.parallax_degrees = parallaxes[parallaxes.size() / 2];
  }
  return c;
}

// The matches as unit bearings and as pixels of a virtual pinhole (the camera's fx, fy, cx, cy
// without distortion); index = the match each entry came from.
struct TwoViewInput {
  double fx = 0, fy = 0, cx = 0, cy = 0, f = 0;
  std::vector<Eigen::Vector3d> f1, f2;
  std::vector<cv::Point2f> p1, p2;
  std::vector<int> index;
  int size() const { return static_cast<int>(index.size()); }
};

TwoViewInput PrepareInput(const factors::Camera& camera, const std::vector<Eigen::Vector2d>& uv1,
                          const std::vector<Eigen::Vector2d>& uv2) {
  TwoViewInput in;
  const std::vector<double>& k = camera.params();
  in.fx = k[0];
  in.fy = k[1];
  in.cx = k[2];
  in.cy = k[3];
  in.f = 0.5 * (in.fx + in.fy);
  for (std::size_t i = 0; i < uv1.size(); ++i) {
    Eigen::Vector3d a, b;
    if (!camera.Unproject(uv1[i], &a) || !camera.Unproject(uv2[i], &b) || a.z() <= 0 ||
        b.z() <= 0) {
      continue;
    }
    in.f1.push_back(a.normalized());
    in.f2.push_back(b.normalized());
    in.p1.emplace_back(static_cast<float>(in.fx * a.x() / a.z() + in.cx),
                       static_cast<float>(in.fy * a.y() / a.z() + in.cy));
    in.p2.emplace_back(static_cast<float>(in.fx * b.x() / b.z() + in.cx),
                       static_cast<float>(in.fy * b.y() / b.z() + in.cy));
    in.index.push_back(static_cast<int>(i));
  }
  return in;
}

// Essential matrix by OpenGV's five-point solver in RANSAC; the pose cam1_from_cam2 (unit
// translation) in *pose; false when RANSAC fails.
bool EstimateEssential(const TwoViewInput& in, const MapInitializerOptions& options,
                       factors::SE3d* pose) {
  opengv::bearingVectors_t b1(in.f1.begin(), in.f1.end()), b2(in.f2.begin(), in.f2.end());
  opengv::relative_pose::CentralRelativeAdapter adapter(b1, b2);
  using Problem = opengv::sac_problems::relative_pose::CentralRelativePoseSacProblem;
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = std::make_shared<Problem>(adapter, Problem::NISTER, /*randomSeed=*/false);
  ransac.threshold_ = 1.0 - std::cos(std::atan(std::sqrt(kChi2One) * options.sigma / in.f));
  ransac.max_iterations_ = options.ransac_iterations;
  if (!ransac.computeModel(0)) return false;
  const opengv::transformation_t T = ransac.model_coefficients_;
  const Eigen::Matrix3d R = T.leftCols<3>();
  *pose = factors::SE3d(factors::SO3d::FromMatrix(R), T.col(3).normalized());
  return true;
}

// ORB-SLAM's homography score: symmetric transfer errors, chi2(2) per direction.
double ScoreHomography(const TwoViewInput& in, const cv::Mat& H, double sigma2,
                       std::vector<bool>* inlier) {
  double score = 0.0;
  Eigen::Matrix3d He;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) He(r, c) = H.at<double>(r, c);
  }
  const Eigen::Matrix3d Hinv = He.inverse();
  for (int i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d x1(in.p1[i].x, in.p1[i].y, 1), x2(in.p2[i].x, in.p2[i].y, 1);
    const Eigen::Vector3d h21 = He * x1, h12 = Hinv * x2;
    const double e2 = (h21.hnormalized() - x2.head<2>()).squaredNorm() / sigma2;
    const double e1 = (h12.hnormalized() - x1.head<2>()).squaredNorm() / sigma2;
    bool ok = true;
    if (e2 < kChi2Two)
      score += kChi2Two - e2;
    else
      ok = false;
    if (e1 < kChi2Two)
      score += kChi2Two - e1;
    else
      ok = false;
    (*inlier)[i] = ok;
  }
  return score;
}

// ORB-SLAM's fundamental score of F = K^-T E K^-1 with E = [t]x R for x1 = R x2 + t
// (x1^T E x2 = 0): point-to-epipolar-line distances, chi2(1) per image.
double ScoreFundamental(const TwoViewInput& in, const factors::SE3d& e_pose, double sigma2,
                        std::vector<bool>* inlier) {
  double score = 0.0;
  Eigen::Matrix3d K;
  K << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1;
  const Eigen::Matrix3d E = factors::SO3d::Hat(e_pose.translation()) * e_pose.rotation().Matrix();
  const Eigen::Matrix3d F = K.inverse().transpose() * E * K.inverse();
  for (int i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d x1(in.p1[i].x, in.p1[i].y, 1), x2(in.p2[i].x, in.p2[i].y, 1);
    const Eigen::Vector3d l1 = F * x2;              // line in image 1
    const Eigen::Vector3d l2 = F.transpose() * x1;  // line in image 2
    const double d1 = x1.dot(l1), d2 = x2.dot(l2);
    const double e1 = d1 * d1 / (l1.head<2>().squaredNorm() * sigma2);
    const double e2 = d2 * d2 / (l2.head<2>().squaredNorm() * sigma2);
    bool ok = true;
    if (e1 < kChi2One)
      score += kChi2Two - e1;
    else
      ok = false;
    if (e2 < kChi2One)
      score += kChi2Two - e2;
    else
      ok = false;
    (*inlier)[i] = ok;
  }
  return score;
}

// The poses of the homography's decompositions (cv::decomposeHomographyMat), each evaluated.
std::vector<Candidate> HomographyCandidates(const TwoViewInput& in, const cv::Mat& H,
                                            const std::vector<bool>& inlier, double max_angle) {
  std::vector<Candidate> candidates;
  cv::Mat Kcv = (cv::Mat_<double>(3, 3) << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
  std::vector<cv::Mat> Rs, ts, normals;
  cv::decomposeHomographyMat(H, Kcv, Rs, ts, normals);
  for (std::size_t s = 0; s < Rs.size(); ++s) {
    // x2 = R x1 + t  (cam2_from_cam1), t in units of the plane distance.
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R(r, c) = Rs[s].at<double>(r, c);
      t[r] = ts[s].at<double>(r, 0);
    }
    if (!(t.norm() > 1e-9)) continue;
    const factors::SE3d cam2_from_cam1(factors::SO3d::FromMatrix(R), t.normalized());
    candidates.push_back(Evaluate(cam2_from_cam1.Inverse(), in.f1, in.f2, inlier, max_angle));
  }
  return candidates;
}

// The best candidate when it is a clear winner with enough points and parallax (ORB-SLAM).
const Candidate* SelectCandidate(std::vector<Candidate>* candidates, bool use_h,
                                 const MapInitializerOptions& options) {
  if (candidates->empty()) return nullptr;
  std::sort(candidates->begin(), candidates->end(),
            [](const Candidate& a, const Candidate& b) { return a.good > b.good; });
  const Candidate& best = (*candidates)[0];
  if (best.good < options.min_triangulated) return nullptr;
  if (candidates->size() > 1 && (*candidates)[1].good > 0.7 * best.good && !use_h) return nullptr;
  if (use_h && candidates->size() > 1 && (*candidates)[1].good > 0.75 * best.good) {
    return nullptr;  // ambiguous planar solution (ORB-SLAM requires a clear winner)
  }
  if (best.parallax_degrees < options.min_parallax_degrees) return nullptr;
  return &best;
}

// Scale: median depth 1 in view 1; fills the result. False when the median is not positive.
bool ScaleToMedianDepth(const Candidate& best, const TwoViewInput& in, TwoViewResult* result) {
  std::vector<double> depths;
  for (const auto& p : best.points) {
    if (p) depths.push_back(p->z());
  }
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const double median = depths[depths.size() / 2];
  if (!(median > 0)) return false;
  const double scale = 1.0 / median;
  result->cam1_from_cam2 =
      factors::SE3d(best.cam1_from_cam2.rotation(), best.cam1_from_cam2.translation() * scale);
  for (int i = 0; i < in.size(); ++i) {
    if (best.points[i]) result->points_in_cam1[in.index[i]] = *best.points[i] * scale;
  }
  result->num_triangulated = best.good;
  result->median_parallax_degrees = best.parallax_degrees;
  result->success = true;
  return true;
}

}  // namespace

TwoViewResult InitializeTwoView(const factors::Camera& camera,
                                const std::vector<Eigen::Vector2d>& uv1,
                                const std::vector<Eigen::Vector2d>& uv2,
                                const MapInitializerOptions& options) {
  options.Check();
  if (uv1.size() != uv2.size()) {
    throw std::invalid_argument("InitializeTwoView: uv1 and uv2 differ in size");
  }
  TwoViewResult result;
  const std::size_t n = uv1.size();
  result.points_in_cam1.assign(n, std::nullopt);
  if (static_cast<int>(n) < options.min_triangulated) return result;
  const TwoViewInput in = PrepareInput(camera, uv1, uv2);
  const int m = in.size();
  if (m < options.min_triangulated) return result;
  const double sigma = options.sigma;
  const double sigma2 = sigma * sigma;

  factors::SE3d e_pose;
  const bool essential_ok = EstimateEssential(in, options, &e_pose);
  cv::Mat H;
  std::vector<uchar> h_mask;
  if (m >= 4) {
    H = cv::findHomography(in.p1, in.p2, cv::RANSAC, std::sqrt(kChi2Two) * sigma, h_mask,
                           options.ransac_iterations * 10, 0.999);
  }
  std::vector<bool> inlier_h(m, false), inlier_f(m, false);
  const double score_h = H.empty() ? 0.0 : ScoreHomography(in, H, sigma2, &inlier_h);
  const double score_f = essential_ok ? ScoreFundamental(in, e_pose, sigma2, &inlier_f) : 0.0;
  result.score_homography = score_h;
  result.score_fundamental = score_f;
  if (score_h + score_f <= 0) return result;
  const bool use_h = !H.empty() && score_h / (score_h + score_f) > options.homography_ratio;
  result.homography = use_h;

  const double max_angle = std::atan(std::sqrt(kChi2Two) * sigma / in.f);
  std::vector<Candidate> candidates;
  if (use_h) {
    candidates = HomographyCandidates(in, H, inlier_h, max_angle);
  } else {
    if (!essential_ok) return result;
    // OpenGV disambiguates the four decompositions internally; also try the twisted pair in
    // case its choice was wrong, and keep the best.
    candidates.push_back(Evaluate(e_pose, in.f1, in.f2, inlier_f, max_angle));
    const factors::SE3d flipped(e_pose.rotation(), -e_pose.translation());
    candidates.push_back(Evaluate(flipped, in.f1, in.f2, inlier_f, max_angle));
  }
  const Candidate* best = SelectCandidate(&candidates, use_h, options);
  if (best == nullptr) return result;
  ScaleToMedianDepth(*best, in, &result);
  return result;
}

}  // namespace cairn::frontend
