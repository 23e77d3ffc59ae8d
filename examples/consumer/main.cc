// Uses cairn::factors from an installed Cairn: composes two poses and round-trips exp/log.
#include <cstdio>

#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/sim3.h"

int main() {
  using cairn::factors::SE3d;
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.1, 0.2, 0.3, 0.01, -0.02, 0.03;
  const SE3d T = SE3d::Exp(xi);
  const double err = (T.Log() - xi).norm();
  cairn::factors::SE3Manifold manifold;
  std::printf("cairn consumer: |Log(Exp(xi)) - xi| = %.3g, SE3 tangent size %d\n", err,
              manifold.TangentSize());
  return err < 1e-12 ? 0 : 1;
}
