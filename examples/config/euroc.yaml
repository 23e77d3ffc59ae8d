# cairn run --dataset euroc --path .../V1_01_easy --config examples/config/euroc.yaml
# EuRoC MAV stereo (752x480, unrectified radtan pair: rectified from the calibration).
deterministic: false
tracker:
  mode: stereo
  features: orb
  extractor: {num_features: 1000, scale_factor: 1.2, num_levels: 8}
  matcher: {ratio: 0.8}
  max_depth_baselines: 40
  max_frames_between_keyframes: 20
  keyframe_tracked_ratio: 0.75
  stereo: {max_disparity: 120}
smoother:
  window_size: 10
  leave_policy: fix
# Place recognition for loop closing and relocalisation (docs/loop_closing.md): the bag-of-words
# plugin with Cairn's default ORB vocabulary.
place_recognition:
  plugin: bow
  options: {vocabulary: default}
