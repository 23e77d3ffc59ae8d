# Rendered sequences (`cairn sim`, `cairn demo`): EuRoC rig, default world.
deterministic: true
tracker:
  mode: stereo
  features: orb
  extractor: {num_features: 800}
  max_depth_baselines: 60
smoother:
  window_size: 8
# Place recognition for loop closing and relocalisation (docs/loop_closing.md): the bag-of-words
# plugin with Cairn's default ORB vocabulary.
place_recognition:
  plugin: bow
  options: {vocabulary: default}
