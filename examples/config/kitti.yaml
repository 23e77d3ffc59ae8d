# cairn run --dataset kitti --path .../sequences/00 --config ...
# KITTI odometry (rectified 1241x376 gray pair, baseline 0.54 m; stereo or mono).
tracker:
  mode: stereo
  features: orb
  extractor: {num_features: 2000}
  max_depth_baselines: 40
  last_frame_radius: 15
  stereo: {max_disparity: 200}
  max_frames_between_keyframes: 10
smoother:
  window_size: 10
# Place recognition for loop closing and relocalisation (docs/loop_closing.md): the bag-of-words
# plugin with Cairn's default ORB vocabulary.
place_recognition:
  plugin: bow
  options: {vocabulary: default}
