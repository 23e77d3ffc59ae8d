// The default simulated sensor head: the EuRoC MAV VI-sensor (Burri et al., "The EuRoC micro aerial
// vehicle datasets", IJRR 2016), i.e. two MT9M034 cameras 752 x 480 with radial-tangential
// distortion and an ADIS16448 IMU that defines the body frame.
//
// Values are those of the dataset's mav0/cam0/sensor.yaml and mav0/cam1/sensor.yaml (identical in
// every EuRoC sequence, e.g. ../shared/data/euroc_v1_01_easy_micro): intrinsics [fu, fv, cu, cv],
// distortion [k1, k2, p1, p2] and T_BS = body_from_cam (body = IMU). Body frame: +x up, +z
// forward, +y to the right; the cameras look along body +z with image y down (about -x). Baseline
// about 0.110 m. IMU noise: factors::ImuNoise's defaults (mav0/imu0/sensor.yaml).
#pragma once

#include "cairn/factors/camera_rig.h"

namespace cairn::sim {

inline constexpr double kEurocCameraRateHz = 20.0;
inline constexpr double kEurocImuRateHz = 200.0;

// cam0 (left) and cam1 (right), named "cam0" and "cam1".
factors::CameraRig EurocStereoRig();

// The rig with every image scaled by `scale` > 0 (width and height rounded, at least 1 pixel):
// focal lengths scale by the actual size ratio and principal points as (c + 0.5) s - 0.5 (pixel
// centres, camera.h); distortion coefficients, which act on normalised coordinates, are kept. For
// small, fast test images. Throws std::invalid_argument for a bad scale.
factors::CameraRig ScaleRigImages(const factors::CameraRig& rig, double scale);

}  // namespace cairn::sim
