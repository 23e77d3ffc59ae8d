#!/usr/bin/python3
"""Writes tiny segmentation ONNX models for the onnx_segmentation mask-provider tests.

  segmentation_bands.onnx  input image [1,1,H,W] float32 in [0,1] (dynamic H, W); output scores
                           [1,3,H/2,W/2]: a 1x1 convolution with fixed weights, then 2x2 average
                           pooling (a strided head). Class scores s0 = 0, s1 = 10 x - 3,
                           s2 = 30 x - 20, so the label is 0 for grey x < 0.3, 1 for
                           0.3 < x < 0.85 and 2 for x > 0.85 (exact bands the tests draw).
  segmentation_rgb.onnx    the same on an RGB input [1,3,H,W] (the mean of the channels).
  segmentation_flat.onnx   input [1,1,H,W], output [1,N] (a flattened map): breaks the contract.

Needs only numpy and onnx (Debian python3-numpy, python3-onnx).
  /usr/bin/python3 scripts/export_segmentation_test_models.py --out BUILD/segmentation_models
"""

import argparse
import os
import sys

import numpy as np

try:
    import onnx
    from onnx import TensorProto, helper, numpy_helper
except ImportError:  # pragma: no cover
    sys.exit("export_segmentation_test_models: the onnx Python package is missing "
             "(Debian: apt-get install python3-onnx)")

OPSET = 17
WEIGHTS = np.array([0.0, 10.0, 30.0], dtype=np.float32)
BIASES = np.array([0.0, -3.0, -20.0], dtype=np.float32)


def bands_model(channels):
    w = np.repeat(WEIGHTS[:, None], channels, axis=1) / channels
    inits = [numpy_helper.from_array(w.reshape(3, channels, 1, 1).astype(np.float32), "w"),
             numpy_helper.from_array(BIASES, "b")]
    nodes = [helper.make_node("Conv", ["image", "w", "b"], ["logits"], kernel_shape=[1, 1]),
             helper.make_node("AveragePool", ["logits"], ["scores"], kernel_shape=[2, 2],
                              strides=[2, 2])]
    graph = helper.make_graph(
        nodes, "segmentation_bands",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, channels, "H", "W"])],
        [helper.make_tensor_value_info("scores", TensorProto.FLOAT, [1, 3, "h", "w"])], inits)
    return graph


def flat_model():
    nodes = [helper.make_node("Flatten", ["image"], ["scores"], axis=1)]
    return helper.make_graph(
        nodes, "segmentation_flat",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 1, "H", "W"])],
        [helper.make_tensor_value_info("scores", TensorProto.FLOAT, [1, "N"])])


def save(graph, path):
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name="cairn export_segmentation_test_models")
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="output folder (created)")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    save(bands_model(1), os.path.join(args.out, "segmentation_bands.onnx"))
    save(bands_model(3), os.path.join(args.out, "segmentation_rgb.onnx"))
    save(flat_model(), os.path.join(args.out, "segmentation_flat.onnx"))


if __name__ == "__main__":
    main()
