# cairn run --dataset euroc --path /tmp/bench60/MH_01_easy --mode stereo --features alike \
#     --config examples/config/euroc_alike.yaml --deterministic
# EuRoC MAV stereo with ALIKE-t (published weights, docs/alike.md). Run from the repository root
# after building test_plugins_alike (it exports build/tests/plugins/alike_models/alike-t.onnx),
# or export it with scripts/export_alike.py and change `model`.
# The network runs at 376x240 (keypoints are mapped back to 752x480): ~0.1 s per stereo frame on
# 2 cores. Rendered 60 s MH_01 (benchmarks/run_slam_benchmark.sh): 1201/1201 frames tracked,
# ATE 0.006 m (projection frame matching; `frame_matching: matcher`: 1201/1201, ATE 0.009 m).
deterministic: false
tracker:
  mode: stereo
  features: alike
  frame_matching: projection
  extractor:
    model: build/tests/plugins/alike_models/alike-t.onnx
    input_width: 376
    input_height: 240
    max_keypoints: 1000
    threads: 1  # the right image is extracted in a second thread
  matcher: {min_similarity: 0.8}
  max_depth_baselines: 40
  max_frames_between_keyframes: 20
  keyframe_tracked_ratio: 0.75
  # ALIKE descriptors are unit vectors: L2 0.65 is cosine similarity 0.79.
  stereo: {max_disparity: 120, max_descriptor_distance: 0.65}
smoother:
  window_size: 10
  leave_policy: fix
