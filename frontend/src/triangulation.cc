#include "cairn/frontend/triangulation.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

namespace cairn::frontend {

std::optional<Eigen::Vector3d> TriangulateDlt(const factors::SE3d& world_from_cam1,
                                              const Eigen::Vector3d& f1,
                                              const factors::SE3d& world_from_cam2,
                                              const Eigen::Vector3d& f2) {
  const factors::SE3d c1w = world_from_cam1.Inverse();
  const factors::SE3d c2w = world_from_cam2.Inverse();
  Eigen::Matrix<double, 3, 4> P1, P2;
  P1 << c1w.rotation().Matrix(), c1w.translation();
  P2 << c2w.rotation().Matrix(), c2w.translation();
  const Eigen::Vector3d n1 = f1 / f1.z();
  const Eigen::Vector3d n2 = f2 / f2.z();
  if (!std::isfinite(n1.squaredNorm()) || !std::isfinite(n2.squaredNorm())) return std::nullopt;
  Eigen::Matrix4d A;
  A.row(0) = n1.x() * P1.row(2) - P1.row(0);
  A.row(1) = n1.y() * P1.row(2) - P1.row(1);
  A.row(2) = n2.x() * P2.row(2) - P2.row(0);
  A.row(3) = n2.y() * P2.row(2) - P2.row(1);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X[3]) < 1e-12) return std::nullopt;
  const Eigen::Vector3d p = X.head<3>() / X[3];
  if (!std::isfinite(p.squaredNorm())) return std::nullopt;
  return p;
}

double ParallaxCosine(const Eigen::Vector3d& p, const Eigen::Vector3d& c1,
                      const Eigen::Vector3d& c2) {
  const Eigen::Vector3d a = p - c1;
  const Eigen::Vector3d b = p - c2;
  const double n = a.norm() * b.norm();
  if (!(n > 0)) return 1.0;
  return std::clamp(a.dot(b) / n, -1.0, 1.0);
}

double AngularError(const factors::SE3d& world_from_cam, const Eigen::Vector3d& f,
                    const Eigen::Vector3d& point_in_world) {
  const Eigen::Vector3d p = world_from_cam.Inverse() * point_in_world;
  const double n = p.norm() * f.norm();
  if (!(n > 0)) return M_PI;
  return std::acos(std::clamp(p.dot(f) / n, -1.0, 1.0));
}

}  // namespace cairn::frontend
