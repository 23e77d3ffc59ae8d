# cairn run --dataset tum --path .../rgbd_dataset_freiburg3_long_office_household --config ...
# TUM RGB-D (640x480, depth in metres, body = colour camera).
tracker:
  mode: rgbd
  features: orb
  extractor: {num_features: 1000}
  min_depth: 0.1
  max_depth: 5.0
  depth_sigma_factor: 0.01
smoother:
  window_size: 10
# Place recognition for loop closing and relocalisation (docs/loop_closing.md): the bag-of-words
# plugin with Cairn's default ORB vocabulary.
place_recognition:
  plugin: bow
  options: {vocabulary: default}
