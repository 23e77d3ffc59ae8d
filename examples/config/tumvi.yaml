# cairn run --dataset tumvi --path .../dataset-room1_512_16 --config ...
# TUM-VI stereo fisheye (512x512 equidistant pair: rectified with cv::fisheye).
tracker:
  mode: stereo
  features: orb
  extractor: {num_features: 1000}
  max_depth_baselines: 40
  stereo: {max_disparity: 100}
smoother:
  window_size: 10
# Place recognition for loop closing and relocalisation (docs/loop_closing.md): the bag-of-words
# plugin with Cairn's default ORB vocabulary.
place_recognition:
  plugin: bow
  options: {vocabulary: default}
