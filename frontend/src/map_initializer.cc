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
  const Eigen::Vector3d c2 = cam1_from_cam2.translation();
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

// The correspondences that unproject in front of both views: unit bearings, and pixels of the
// virtual pinhole (the camera's fx, fy, cx, cy without distortion) for the homography and F.
struct TwoViewMatches {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<Eigen::Vector3d> f1, f2;
  std::vector<cv::Point2f> p1, p2;
  std::vector<int> index;  // into the caller's uv1 / uv2
  int size() const { return static_cast<int>(index.size()); }
  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
};

TwoViewMatches Unproject(const factors::Camera& camera, const std::vector<Eigen::Vector2d>& uv1,
                         const std::vector<Eigen::Vector2d>& uv2) {
  TwoViewMatches m;
  const std::vector<double>& k = camera.params();
  m.fx = k[0], m.fy = k[1], m.cx = k[2], m.cy = k[3];
  for (std::size_t i = 0; i < uv1.size(); ++i) {
    Eigen::Vector3d a, b;
    if (!camera.Unproject(uv1[i], &a) || !camera.Unproject(uv2[i], &b) || a.z() <= 0 ||
        b.z() <= 0) {
      continue;
    }
    m.f1.push_back(a.normalized());
    m.f2.push_back(b.normalized());
    m.p1.emplace_back(static_cast<float>(m.fx * a.x() / a.z() + m.cx),
                      static_cast<float>(m.fy * a.y() / a.z() + m.cy));
    m.p2.emplace_back(static_cast<float>(m.fx * b.x() / b.z() + m.cx),
                      static_cast<float>(m.fy * b.y() / b.z() + m.cy));
    m.index.push_back(static_cast<int>(i));
  }
  return m;
}

// OpenGV's five-point solver (Nister) in RANSAC; cam1_from_cam2 with a unit baseline, or nullopt.
std::optional<factors::SE3d> EstimateEssential(const TwoViewMatches& m,
                                               const MapInitializerOptions& options) {
  const double f = 0.5 * (m.fx + m.fy);
  opengv::bearingVectors_t b1(m.f1.begin(), m.f1.end()), b2(m.f2.begin(), m.f2.end());
  opengv::relative_pose::CentralRelativeAdapter adapter(b1, b2);
  using Problem = opengv::sac_problems::relative_pose::CentralRelativePoseSacProblem;
  opengv::sac::Ransac<Problem> ransac;
  ransac.sac_model_ = std::make_shared<Problem>(adapter, Problem::NISTER, /*randomSeed=*/false);
  ransac.threshold_ = 1.0 - std::cos(std::atan(std::sqrt(kChi2One) * options.sigma / f));
  ransac.max_iterations_ = options.ransac_iterations;
  if (!ransac.computeModel(0)) return std::nullopt;
  const opengv::transformation_t T = ransac.model_coefficients_;
  const Eigen::Matrix3d R = T.leftCols<3>();
  return factors::SE3d(factors::SO3d::FromMatrix(R), T.col(3).normalized());
}

// ORB-SLAM's symmetric transfer score of H (x2 = H x1) and its inliers (chi2(2) both ways).
double ScoreHomography(const cv::Mat& H, const TwoViewMatches& m, double sigma2,
                       std::vector<bool>* inlier) {
  Eigen::Matrix3d He;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) He(r, c) = H.at<double>(r, c);
  }
  const Eigen::Matrix3d Hinv = He.inverse();
  double score = 0.0;
  for (int i = 0; i < m.size(); ++i) {
    const Eigen::Vector3d x1(m.p1[i].x, m.p1[i].y, 1), x2(m.p2[i].x, m.p2[i].y, 1);
    const double e2 = ((He * x1).hnormalized() - x2.head<2>()).squaredNorm() / sigma2;
    const double e1 = ((Hinv * x2).hnormalized() - x1.head<2>()).squaredNorm() / sigma2;
    bool in = true;
    for (const double e : {e2, e1}) {
      if (e < kChi2Two) {
        score += kChi2Two - e;
      } else {
        in = false;
      }
    }
    (*inlier)[i] = in;
  }
  return score;
}

// ORB-SLAM's score of the fundamental matrix F = K^-T E K^-1, E = [t]x R for x1 = R x2 + t
// (x1^T E x2 = 0): point-to-epipolar-line distances both ways against chi2(1), scored with
// chi2(2) as in ORB-SLAM.
double ScoreFundamental(const factors::SE3d& cam1_from_cam2, const TwoViewMatches& m, double sigma2,
                        std::vector<bool>* inlier) {
  const Eigen::Matrix3d K_inv = m.K().inverse();
  const Eigen::Matrix3d E =
      factors::SO3d::Hat(cam1_from_cam2.translation()) * cam1_from_cam2.rotation().Matrix();
  const Eigen::Matrix3d F = K_inv.transpose() * E * K_inv;
  double score = 0.0;
  for (int i = 0; i < m.size(); ++i) {
    const Eigen::Vector3d x1(m.p1[i].x, m.p1[i].y, 1), x2(m.p2[i].x, m.p2[i].y, 1);
    const Eigen::Vector3d l1 = F * x2;              // line in image 1
    const Eigen::Vector3d l2 = F.transpose() * x1;  // line in image 2
    const double d1 = x1.dot(l1), d2 = x2.dot(l2);
    const double e1 = d1 * d1 / (l1.head<2>().squaredNorm() * sigma2);
    const double e2 = d2 * d2 / (l2.head<2>().squaredNorm() * sigma2);
    bool in = true;
    for (const double e : {e1, e2}) {
      if (e < kChi2One) {
        score += kChi2Two - e;
      } else {
        in = false;
      }
    }
    (*inlier)[i] = in;
  }
  return score;
}

// The decompositions of H (cv::decomposeHomographyMat), each triangulated.
std::vector<Candidate> HomographyCandidates(const cv::Mat& H, const TwoViewMatches& m,
                                            const std::vector<bool>& inlier, double max_angle) {
  cv::Mat Kcv = (cv::Mat_<double>(3, 3) << m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1);
  std::vector<cv::Mat> Rs, ts, normals;
  cv::decomposeHomographyMat(H, Kcv, Rs, ts, normals);
  std::vector<Candidate> candidates;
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
    candidates.push_back(Evaluate(cam2_from_cam1.Inverse(), m.f1, m.f2, inlier, max_angle));
  }
  return candidates;
}

// The best candidate when it is a clear winner (ORB-SLAM: the runner-up under 0.7 of its
// triangulated points for E, 0.75 for H) with enough points and parallax; nullptr otherwise.
const Candidate* SelectCandidate(std::vector<Candidate>* candidates, bool homography,
                                 const MapInitializerOptions& options) {
  if (candidates->empty()) return nullptr;
  std::sort(candidates->begin(), candidates->end(),
            [](const Candidate& a, const Candidate& b) { return a.good > b.good; });
  const Candidate& best = (*candidates)[0];
  if (best.good < options.min_triangulated) return nullptr;
  const double ambiguity = homography ? 0.75 : 0.7;
  if (candidates->size() > 1 && (*candidates)[1].good > ambiguity * best.good) return nullptr;
  if (best.parallax_degrees < options.min_parallax_degrees) return nullptr;
  return &best;
}

// Fills `result` from the winner, scaled to median depth 1 in view 1; false when degenerate.
bool ScaleToUnitMedianDepth(const Candidate& best, const TwoViewMatches& m, TwoViewResult* result) {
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
  for (int i = 0; i < m.size(); ++i) {
    if (best.points[i]) result->points_in_cam1[m.index[i]] = *best.points[i] * scale;
  }
  result->num_triangulated = best.good;
  result->median_parallax_degrees = best.parallax_degrees;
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
  result.points_in_cam1.assign(uv1.size(), std::nullopt);
  if (static_cast<int>(uv1.size()) < options.min_triangulated) return result;
  const TwoViewMatches m = Unproject(camera, uv1, uv2);
  if (m.size() < options.min_triangulated) return result;
  const double sigma2 = options.sigma * options.sigma;

  // Both models, scored as ORB-SLAM does; the homography wins above homography_ratio.
  const std::optional<factors::SE3d> e_pose = EstimateEssential(m, options);
  cv::Mat H;
  std::vector<uchar> h_mask;
  if (m.size() >= 4) {
    H = cv::findHomography(m.p1, m.p2, cv::RANSAC, std::sqrt(kChi2Two) * options.sigma, h_mask,
                           options.ransac_iterations * 10, 0.999);
  }
  std::vector<bool> inlier_h(m.size(), false), inlier_f(m.size(), false);
  const double score_h = H.empty() ? 0.0 : ScoreHomography(H, m, sigma2, &inlier_h);
  const double score_f = e_pose ? ScoreFundamental(*e_pose, m, sigma2, &inlier_f) : 0.0;
  result.score_homography = score_h;
  result.score_fundamental = score_f;
  if (score_h + score_f <= 0) return result;
  const bool use_h = !H.empty() && score_h / (score_h + score_f) > options.homography_ratio;
  result.homography = use_h;

  const double max_angle = std::atan(std::sqrt(kChi2Two) * options.sigma / (0.5 * (m.fx + m.fy)));
  std::vector<Candidate> candidates;
  if (use_h) {
    candidates = HomographyCandidates(H, m, inlier_h, max_angle);
  } else {
    if (!e_pose) return result;
    // OpenGV disambiguates the four decompositions internally; also try the twisted pair in
    // case its choice was wrong, and keep the best.
    candidates.push_back(Evaluate(*e_pose, m.f1, m.f2, inlier_f, max_angle));
    const factors::SE3d flipped(e_pose->rotation(), -e_pose->translation());
    candidates.push_back(Evaluate(flipped, m.f1, m.f2, inlier_f, max_angle));
  }
  const Candidate* best = SelectCandidate(&candidates, use_h, options);
  if (best == nullptr) return result;
  result.success = ScaleToUnitMedianDepth(*best, m, &result);
  return result;
}

}  // namespace cairn::frontend
