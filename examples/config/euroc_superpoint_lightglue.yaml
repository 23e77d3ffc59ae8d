# cairn run --dataset euroc --path .../V1_01_easy --mode stereo \
#     --config examples/config/euroc_superpoint_lightglue.yaml
# EuRoC MAV stereo with SuperPoint + LightGlue (SL-SLAM's front-end). The two ONNX files are the
# published exports (docs/superpoint_lightglue.md says where to get them); put them at these
# paths or change them. LightGlue also does the frame-to-frame tracking (`frame_matching:
# matcher`), as in SL-SLAM, instead of the constant-velocity projection search.
# On a CPU, int8 versions run about 2.3x (SuperPoint) and 1.3x (LightGlue) faster:
#   /usr/bin/python3 scripts/quantize_onnx.py models/superpoint.onnx models/superpoint_int8.onnx \
#       --calibration .../mav0/cam0/data
#   /usr/bin/python3 scripts/quantize_onnx.py models/superpoint_lightglue.onnx \
#       models/superpoint_lightglue_int8.onnx
# and name those files below (docs/superpoint_lightglue.md: fidelity and caveats).
deterministic: false
tracker:
  mode: stereo
  features: superpoint_lightglue
  frame_matching: matcher
  extractor:
    extractor_model: models/superpoint.onnx
    input_width: 400  # SL-SLAM's network input size
    input_height: 300
    max_keypoints: 1000
    adaptive_threshold: true
  matcher: {matcher_model: models/superpoint_lightglue.onnx, min_score: 0.1}
  max_depth_baselines: 40
  max_frames_between_keyframes: 20
  keyframe_tracked_ratio: 0.75
  # SuperPoint descriptors are unit vectors (L2 distance, at most 2).
  stereo: {max_disparity: 120, max_descriptor_distance: 0.7}
smoother:
  window_size: 10
  leave_policy: fix
