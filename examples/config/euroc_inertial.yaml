# cairn run --dataset euroc --path .../V1_01_easy --config examples/config/euroc_inertial.yaml
# EuRoC MAV stereo-inertial (docs/visual_inertial.md): the stereo settings of euroc.yaml plus the
# IMU (noise densities from mav0/imu0/sensor.yaml).
deterministic: false
tracker:
  mode: stereo-inertial
  features: orb
  extractor: {num_features: 1000, scale_factor: 1.2, num_levels: 8}
  matcher: {ratio: 0.8}
  max_depth_baselines: 40
  max_frames_between_keyframes: 20
  keyframe_tracked_ratio: 0.75
  stereo: {max_disparity: 120}
  max_inertial_only_seconds: 2.0
smoother:
  window_size: 10
  leave_policy: fix
inertial:
  max_gap: 0.05
  static_initialization: true
  static_init: {window: 1.0, max_accel_std: 2.0, max_gyro_std: 0.2}
  static_max_translation: 0.02
  dynamic_init: {min_keyframes: 8, min_duration: 1.5}
  refine_after: [5.0, 15.0]
place_recognition:
  plugin: bow
  options: {vocabulary: default}
