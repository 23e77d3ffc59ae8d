#!/usr/bin/python3
"""Writes SuperPoint- and LightGlue-shaped ONNX test models and their golden tensors.

The models have exactly the interfaces of the published exports (docs/superpoint_lightglue.md) but
small seeded random weights, so the plugin's tests need no downloaded pretrained weights:

  superpoint_end2end.onnx   input  image [1,1,H,W] float32 in [0,1]
                            output keypoints [1,N,2] int64 (x, y), scores [1,N] float32,
                                   descriptors [1,N,256] float32 (unit rows)
                            (the LightGlue-ONNX export: softmax, depth-to-space, NMS by max pooling,
                            border removal, threshold, top-k, GridSample descriptor sampling)
  superpoint_raw.onnx       input  image; output semi [1,65,H/8,W/8] (detector logits),
                            desc [1,256,H/8,W/8] (coarse descriptors, not normalised): the same
                            weights, so the C++ post-processing must reproduce the end-to-end outputs
  lightglue_random.onnx     inputs kpts0 [1,N,2], kpts1 [1,M,2] (normalised keypoints), desc0 [1,N,256],
                            desc1 [1,M,256] float32; outputs matches0 [K,2] int64, mscores0 [K] float32
                            (one self + cross attention layer with random weights, LightGlue's
                            assignment: dual log-softmax + log-sigmoid matchability, mutual check,
                            threshold)
  lightglue_identity.onnx   the same graph with the residual branches zero and the final projection a
                            scaled identity: it matches a permuted noisy copy of a descriptor set exactly

Goldens: raw little-endian tensors golden/<name>.bin described by manifest.json (dtype, shape, file),
computed by a numpy re-implementation of the same graphs (onnx 1.12 has no reference evaluator), so
ONNX Runtime's results are checked against an independent implementation. The script checks that
every discrete decision (NMS, threshold, top-k, argmax, mutual check) is stable under 1e-5 relative
perturbations of the network outputs, so float32 inference cannot flip one.

Needs only numpy and onnx (Debian python3-numpy, python3-onnx).
  /usr/bin/python3 scripts/export_test_models.py --out BUILD/test_models
"""

import argparse
import json
import os
import sys

import numpy as np

try:
    import onnx
    from onnx import TensorProto, helper, numpy_helper
except ImportError:  # pragma: no cover
    sys.exit("export_test_models: the onnx Python package is missing (Debian: apt-get install python3-onnx)")

OPSET = 17
DESC_DIM = 256
CELL = 8

# SuperPoint post-processing baked into the end-to-end test model (LightGlue-ONNX defaults, except the
# threshold, chosen for the random weights' score range).
NMS_RADIUS = 4
REMOVE_BORDERS = 4
MAX_KEYPOINTS = 200
# LightGlue's filter_threshold.
MATCH_THRESHOLD = 0.1
# The identity matcher's final projection: sim = IDENTITY_GAIN^2 / sqrt(256) * <d0, d1>.
IDENTITY_GAIN = 32.0
IDENTITY_MATCHABILITY_BIAS = 12.0

GOLDEN_HEIGHT = 126  # Not multiples of 8: the coarse maps are floor(H/8) x floor(W/8).
GOLDEN_WIDTH = 170


# ---- numpy reference implementation ----------------------------------------------------------------

def conv2d(x, w, b, pad):
    """x [C,H,W], w [O,C,k,k] -> [O,H',W'] (stride 1), float64."""
    c, h, wd = x.shape
    o, _, k, _ = w.shape
    xp = np.pad(x, ((0, 0), (pad, pad), (pad, pad)))
    ho, wo = h + 2 * pad - k + 1, wd + 2 * pad - k + 1
    cols = np.empty((c, k, k, ho, wo))
    for i in range(k):
        for j in range(k):
            cols[:, i, j] = xp[:, i:i + ho, j:j + wo]
    out = np.tensordot(w.astype(np.float64), cols, axes=([1, 2, 3], [0, 1, 2]))
    return out + b.astype(np.float64)[:, None, None]


def relu(x):
    return np.maximum(x, 0.0)


def maxpool2(x):
    c, h, w = x.shape
    h2, w2 = h // 2, w // 2
    return x[:, :2 * h2, :2 * w2].reshape(c, h2, 2, w2, 2).max(axis=(2, 4))


def maxpool_same(x, r):
    """[H,W] max over a (2r+1)^2 window, padding ignored (ONNX/torch MaxPool semantics)."""
    h, w = x.shape
    xp = np.full((h + 2 * r, w + 2 * r), -np.inf)
    xp[r:r + h, r:r + w] = x
    out = np.full((h, w), -np.inf)
    for i in range(2 * r + 1):
        for j in range(2 * r + 1):
            out = np.maximum(out, xp[i:i + h, j:j + w])
    return out


def softmax(x, axis):
    e = np.exp(x - x.max(axis=axis, keepdims=True))
    return e / e.sum(axis=axis, keepdims=True)


def log_softmax(x, axis):
    m = x.max(axis=axis, keepdims=True)
    return x - m - np.log(np.exp(x - m).sum(axis=axis, keepdims=True))


def softplus(x):
    return np.logaddexp(0.0, x)


def l2_normalise(x, axis):
    n = np.sqrt((x * x).sum(axis=axis, keepdims=True))
    return x / np.maximum(n, 1e-12)


def superpoint_heads(weights, image):
    """image [H,W] float -> semi [65,Hc,Wc], desc [256,Hc,Wc] (raw, float64)."""
    x = image[None].astype(np.float64)
    for name in ("conv1", "conv2", "conv3"):
        x = maxpool2(relu(conv2d(x, weights[name + ".w"], weights[name + ".b"], 1)))
    p = relu(conv2d(x, weights["convPa.w"], weights["convPa.b"], 1))
    semi = conv2d(p, weights["convPb.w"], weights["convPb.b"], 0)
    d = relu(conv2d(x, weights["convDa.w"], weights["convDa.b"], 1))
    desc = conv2d(d, weights["convDb.w"], weights["convDb.b"], 0)
    return semi, desc


def score_map(semi):
    """softmax over the 65 channels, drop the dustbin, depth-to-space: [Hc*8, Wc*8]."""
    prob = softmax(semi, 0)[:-1]
    _, hc, wc = prob.shape
    return prob.reshape(CELL, CELL, hc, wc).transpose(2, 0, 3, 1).reshape(hc * CELL, wc * CELL)


def simple_nms(scores, r):
    zeros = np.zeros_like(scores)
    max_mask = scores == maxpool_same(scores, r)
    for _ in range(2):
        supp_mask = maxpool_same(max_mask.astype(np.float64), r) > 0
        supp_scores = np.where(supp_mask, zeros, scores)
        new_max_mask = supp_scores == maxpool_same(supp_scores, r)
        max_mask = max_mask | (new_max_mask & ~supp_mask)
    return np.where(max_mask, scores, zeros)


def select_keypoints(scores, threshold, max_keypoints):
    """NMS, border removal, threshold, stable top-k: keypoints [N,2] (x, y) int64, scores [N]."""
    s = simple_nms(scores, NMS_RADIUS)
    b = REMOVE_BORDERS
    s[:b, :] = -1
    s[-b:, :] = -1
    s[:, :b] = -1
    s[:, -b:] = -1
    ys, xs = np.nonzero(s > threshold)  # Row-major, like ONNX NonZero.
    sc = s[ys, xs]
    order = np.argsort(-sc, kind="stable")[:max_keypoints]  # TopK: ties by lower index.
    return np.stack([xs[order], ys[order]], axis=1).astype(np.int64), sc[order]


def grid_sample_align_corners(feat, gx, gy):
    """Bilinear GridSample, align_corners=1, zero padding. feat [C,h,w]; gx, gy [N] in [-1,1]."""
    c, h, w = feat.shape
    x = (gx + 1) / 2 * (w - 1)
    y = (gy + 1) / 2 * (h - 1)
    x0 = np.floor(x).astype(np.int64)
    y0 = np.floor(y).astype(np.int64)
    out = np.zeros((c, len(gx)))
    for dx in (0, 1):
        for dy in (0, 1):
            xi, yi = x0 + dx, y0 + dy
            wgt = (1 - np.abs(x - xi)) * (1 - np.abs(y - yi))
            ok = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
            vals = np.zeros((c, len(gx)))
            vals[:, ok] = feat[:, yi[ok], xi[ok]]
            out += vals * wgt
    return out


def sample_descriptors(keypoints, desc):
    """SuperPoint's convention: coarse cell centres at 8 * i + 3.5 (LightGlue sample_descriptors)."""
    _, hc, wc = desc.shape
    desc = l2_normalise(desc, 0)
    kp = keypoints.astype(np.float64) - CELL / 2 + 0.5
    gx = kp[:, 0] / (wc * CELL - CELL / 2 - 0.5) * 2 - 1
    gy = kp[:, 1] / (hc * CELL - CELL / 2 - 0.5) * 2 - 1
    return l2_normalise(grid_sample_align_corners(desc, gx, gy), 0).T  # [N,256]


def superpoint_reference(weights, image, threshold):
    semi, desc = superpoint_heads(weights, image)
    kp, sc = select_keypoints(score_map(semi), threshold, MAX_KEYPOINTS)
    return semi, desc, kp, sc, sample_descriptors(kp, desc)


def layer_norm(x, g, b):
    mu = x.mean(-1, keepdims=True)
    var = ((x - mu) ** 2).mean(-1, keepdims=True)
    return (x - mu) / np.sqrt(var + 1e-5) * g + b


def lightglue_scores(w, kpts0, kpts1, desc0, desc1):
    """[N,2],[M,2],[N,256],[M,256] -> log assignment scores [N,M] (float64)."""
    d = DESC_DIM

    def encode(k, x):
        return x + np.cos(k @ w["pos.wr"]) @ w["pos.wp"]

    def attend(q, k, v):
        return softmax(q @ k.T / np.sqrt(d), 1) @ v

    def ffn(prefix, x, msg):
        h = np.concatenate([x, msg], -1) @ w[prefix + ".w1"] + w[prefix + ".b1"]
        h = relu(layer_norm(h, w[prefix + ".ln_g"], w[prefix + ".ln_b"]))
        return x + h @ w[prefix + ".w2"] + w[prefix + ".b2"]

    x0 = encode(kpts0, desc0.astype(np.float64))
    x1 = encode(kpts1, desc1.astype(np.float64))
    for name in ("self", "cross"):
        q0, q1 = x0 @ w[name + ".wq"], x1 @ w[name + ".wq"]
        v0, v1 = x0 @ w[name + ".wv"], x1 @ w[name + ".wv"]
        if name == "self":
            m0, m1 = attend(q0, q0, v0), attend(q1, q1, v1)
        else:
            m0, m1 = attend(q0, q1, v1), attend(q1, q0, v0)
        m0, m1 = m0 @ w[name + ".wo"], m1 @ w[name + ".wo"]
        x0, x1 = ffn(name + ".ffn", x0, m0), ffn(name + ".ffn", x1, m1)
    md0 = (x0 @ w["final.w"] + w["final.b"]) / d ** 0.25
    md1 = (x1 @ w["final.w"] + w["final.b"]) / d ** 0.25
    sim = md0 @ md1.T
    z0 = x0 @ w["match.w"] + w["match.b"]  # [N,1]
    z1 = x1 @ w["match.w"] + w["match.b"]  # [M,1]
    return log_softmax(sim, 1) + log_softmax(sim, 0) - softplus(-z0) - softplus(-z1).T


def filter_matches(scores, threshold):
    m0 = scores.argmax(1)
    m1 = scores.argmax(0)
    max0 = scores.max(1)
    mutual = m1[m0] == np.arange(scores.shape[0])
    mscores = np.where(mutual, np.exp(max0), 0.0)
    valid = np.nonzero(mscores > threshold)[0]
    return np.stack([valid, m0[valid]], 1).astype(np.int64), mscores[valid]


def normalise_keypoints(kpts, width, height):
    """LightGlue-ONNX normalize_keypoints(kpts, h, w), in float32 like the C++ plugin."""
    k = kpts.astype(np.float32)
    shift = np.array([width / 2.0, height / 2.0], dtype=np.float32)
    scale = np.float32(max(width, height) / 2.0)
    return ((k - shift) / scale).astype(np.float32)


# ---- weights ---------------------------------------------------------------------------------------

def superpoint_weights(rng):
    def conv(o, c, k, gain=1.0):
        std = gain * np.sqrt(2.0 / (c * k * k))
        return (rng.normal(0, std, (o, c, k, k)).astype(np.float32),
                rng.normal(0, 0.05, (o,)).astype(np.float32))

    w = {}
    for name, (o, c, k, gain) in {
        "conv1": (16, 1, 3, 4.0), "conv2": (32, 16, 3, 1.0), "conv3": (32, 32, 3, 1.0),
        "convPa": (64, 32, 3, 1.0), "convPb": (65, 64, 1, 1.5),
        "convDa": (64, 32, 3, 1.0), "convDb": (DESC_DIM, 64, 1, 1.0),
    }.items():
        w[name + ".w"], w[name + ".b"] = conv(o, c, k, gain)
    return w


def lightglue_weights(rng, identity):
    d = DESC_DIM
    f32 = np.float32

    def lin(i, o, gain):
        return rng.normal(0, gain / np.sqrt(i), (i, o)).astype(f32)

    w = {"pos.wr": rng.normal(0, 1.0, (2, 32)).astype(f32), "pos.wp": lin(32, d, 0.3)}
    for name in ("self", "cross"):
        w[name + ".wq"], w[name + ".wv"], w[name + ".wo"] = lin(d, d, 1.0), lin(d, d, 1.0), lin(d, d, 1.0)
        w[name + ".ffn.w1"], w[name + ".ffn.b1"] = lin(2 * d, d, 1.0), np.zeros(d, f32)
        w[name + ".ffn.ln_g"] = (1 + rng.normal(0, 0.1, d)).astype(f32)
        w[name + ".ffn.ln_b"] = rng.normal(0, 0.1, d).astype(f32)
        w[name + ".ffn.w2"], w[name + ".ffn.b2"] = lin(d, d, 0.02), rng.normal(0, 0.002, d).astype(f32)
    w["final.w"], w["final.b"] = (np.eye(d, dtype=f32) * 16.0 + lin(d, d, 4.0)), np.zeros(d, f32)
    w["match.w"], w["match.b"] = lin(d, 1, 1.0), np.array([2.0], f32)
    if identity:
        w["pos.wp"][:] = 0
        for name in ("self", "cross"):
            w[name + ".ffn.w2"][:] = 0
            w[name + ".ffn.b2"][:] = 0
        w["final.w"] = np.eye(d, dtype=f32) * f32(IDENTITY_GAIN)
        w["match.w"][:] = 0
        w["match.b"][:] = IDENTITY_MATCHABILITY_BIAS
    return w


# ---- ONNX graph building ---------------------------------------------------------------------------

class Graph:
    def __init__(self):
        self.nodes, self.inits, self.count = [], [], 0

    def const(self, value, dtype=np.float32, name=None):
        self.count += 1
        name = name or "const_%d" % self.count
        self.inits.append(numpy_helper.from_array(np.asarray(value, dtype=dtype), name))
        return name

    def op(self, op_type, inputs, outputs=1, name=None, **attrs):
        self.count += 1
        if isinstance(outputs, int):
            outs = ["%s_%d_%d" % (op_type.lower(), self.count, i) for i in range(outputs)]
        else:
            outs = list(outputs)
        self.nodes.append(helper.make_node(op_type, inputs, outs, name=name or "%s_%d" % (op_type, self.count), **attrs))
        return outs[0] if len(outs) == 1 else outs

    def model(self, name, inputs, outputs, doc):
        graph = helper.make_graph(self.nodes, name, inputs, outputs, self.inits)
        model = helper.make_model(graph, producer_name="cairn export_test_models.py",
                                  opset_imports=[helper.make_opsetid("", OPSET)])
        model.ir_version = 8
        model.doc_string = doc
        onnx.checker.check_model(model)
        return model


def l2_normalise_node(g, x, axis):
    n = g.op("ReduceL2", [x], axes=[axis], keepdims=1)
    return g.op("Div", [x, g.op("Max", [n, g.const(1e-12)])])


def superpoint_backbone(g, w):
    x = "image"
    for name in ("conv1", "conv2", "conv3"):
        x = g.op("Conv", [x, g.const(w[name + ".w"]), g.const(w[name + ".b"])], pads=[1, 1, 1, 1])
        x = g.op("MaxPool", [g.op("Relu", [x])], kernel_shape=[2, 2], strides=[2, 2])
    p = g.op("Relu", [g.op("Conv", [x, g.const(w["convPa.w"]), g.const(w["convPa.b"])], pads=[1, 1, 1, 1])])
    d = g.op("Relu", [g.op("Conv", [x, g.const(w["convDa.w"]), g.const(w["convDa.b"])], pads=[1, 1, 1, 1])])
    return p, d


def image_input():
    return helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 1, "height", "width"])


def superpoint_raw_model(w):
    g = Graph()
    p, d = superpoint_backbone(g, w)
    g.op("Conv", [p, g.const(w["convPb.w"]), g.const(w["convPb.b"])], outputs=["semi"])
    g.op("Conv", [d, g.const(w["convDb.w"]), g.const(w["convDb.b"])], outputs=["desc"])
    return g.model(
        "superpoint_raw", [image_input()],
        [helper.make_tensor_value_info("semi", TensorProto.FLOAT, [1, 65, "height_8", "width_8"]),
         helper.make_tensor_value_info("desc", TensorProto.FLOAT, [1, DESC_DIM, "height_8", "width_8"])],
        "SuperPoint-shaped raw heads with seeded random weights (Cairn test model)")


def nms_node(g, scores, r):
    """simple_nms on a [1,1,H,W] tensor."""
    k = 2 * r + 1

    def pool(x):
        return g.op("MaxPool", [x], kernel_shape=[k, k], strides=[1, 1], pads=[r, r, r, r])

    zero = g.const(0.0)
    max_mask = g.op("Equal", [scores, pool(scores)])
    for _ in range(2):
        supp_mask = g.op("Greater", [pool(g.op("Cast", [max_mask], to=TensorProto.FLOAT)), zero])
        supp_scores = g.op("Where", [supp_mask, zero, scores])
        new_max = g.op("Equal", [supp_scores, pool(supp_scores)])
        max_mask = g.op("Or", [max_mask, g.op("And", [new_max, g.op("Not", [supp_mask])])])
    return g.op("Where", [max_mask, scores, zero])


def superpoint_end2end_model(w, threshold):
    g = Graph()
    p, d = superpoint_backbone(g, w)
    semi = g.op("Conv", [p, g.const(w["convPb.w"]), g.const(w["convPb.b"])])
    desc = g.op("Conv", [d, g.const(w["convDb.w"]), g.const(w["convDb.b"])])
    i64 = np.int64
    # Scores: softmax over 65, drop the dustbin, depth-to-space (DCR = SuperPoint's reshape).
    prob = g.op("Slice", [g.op("Softmax", [semi], axis=1), g.const([0], i64), g.const([64], i64), g.const([1], i64)])
    heat = g.op("DepthToSpace", [prob], blocksize=CELL, mode="DCR")  # [1,1,H8,W8]
    heat = nms_node(g, heat, NMS_RADIUS)
    heat = g.op("Squeeze", [heat, g.const([0, 1], i64)])  # [H8,W8]
    b = REMOVE_BORDERS
    inner = g.op("Slice", [heat, g.const([b, b], i64), g.const([-b, -b], i64), g.const([0, 1], i64)])
    heat = g.op("Pad", [inner, g.const([b, b, b, b], i64), g.const(-1.0)], mode="constant")
    # Threshold (row-major NonZero), top-k by score.
    idx = g.op("Transpose", [g.op("NonZero", [g.op("Greater", [heat, g.const(threshold)])])], perm=[1, 0])  # [N,2] (y,x)
    sel = g.op("GatherND", [heat, idx])  # [N]
    k = g.op("Min", [g.op("Shape", [sel]), g.const([MAX_KEYPOINTS], i64)])
    top_scores, top_idx = g.op("TopK", [sel, k], outputs=2, axis=0, largest=1, sorted=1)
    yx = g.op("Gather", [idx, top_idx], axis=0)
    xy = g.op("Gather", [yx, g.const([1, 0], i64)], axis=1)  # [N,2] (x,y)
    g.op("Unsqueeze", [xy, g.const([0], i64)], outputs=["keypoints"])
    g.op("Unsqueeze", [top_scores, g.const([0], i64)], outputs=["scores"])
    # Descriptors: normalise the coarse map, GridSample at the keypoints, normalise.
    desc = l2_normalise_node(g, desc, 1)
    hw = g.op("Cast", [g.op("Slice", [g.op("Shape", [desc]), g.const([2], i64), g.const([4], i64)])],
              to=TensorProto.FLOAT)  # [hc, wc]
    wh = g.op("Gather", [hw, g.const([1, 0], i64)])  # [wc, hc]
    denom = g.op("Sub", [g.op("Mul", [wh, g.const(float(CELL))]), g.const(CELL / 2 + 0.5)])
    kp = g.op("Sub", [g.op("Cast", [xy], to=TensorProto.FLOAT), g.const(CELL / 2 - 0.5)])
    grid = g.op("Sub", [g.op("Mul", [g.op("Div", [kp, denom]), g.const(2.0)]), g.const(1.0)])
    grid = g.op("Unsqueeze", [grid, g.const([0, 1], i64)])  # [1,1,N,2]
    sampled = g.op("GridSample", [desc, grid], align_corners=1, mode="bilinear", padding_mode="zeros")
    sampled = g.op("Reshape", [sampled, g.const([1, DESC_DIM, -1], i64)])  # [1,256,N]
    sampled = l2_normalise_node(g, sampled, 1)
    g.op("Transpose", [sampled], outputs=["descriptors"], perm=[0, 2, 1])
    return g.model(
        "superpoint_end2end", [image_input()],
        [helper.make_tensor_value_info("keypoints", TensorProto.INT64, [1, "num_keypoints", 2]),
         helper.make_tensor_value_info("scores", TensorProto.FLOAT, [1, "num_keypoints"]),
         helper.make_tensor_value_info("descriptors", TensorProto.FLOAT, [1, "num_keypoints", DESC_DIM])],
        "SuperPoint-shaped end-to-end extractor with seeded random weights (Cairn test model)")


def lightglue_model(w, name, doc):
    g = Graph()
    i64 = np.int64
    d = DESC_DIM

    def linear(x, wname, bname=None):
        y = g.op("MatMul", [x, g.const(w[wname])])
        return g.op("Add", [y, g.const(w[bname])]) if bname else y

    def encode(k, x):
        return g.op("Add", [x, g.op("MatMul", [g.op("Cos", [linear(k, "pos.wr")]), g.const(w["pos.wp"])])])

    def attend(q, k, v):
        kt = g.op("Transpose", [k], perm=[0, 2, 1])
        logits = g.op("Div", [g.op("MatMul", [q, kt]), g.const(np.sqrt(d))])
        return g.op("MatMul", [g.op("Softmax", [logits], axis=-1), v])

    def ffn(prefix, x, msg):
        h = linear(g.op("Concat", [x, msg], axis=-1), prefix + ".w1", prefix + ".b1")
        h = g.op("LayerNormalization", [h, g.const(w[prefix + ".ln_g"]), g.const(w[prefix + ".ln_b"])],
                 axis=-1, epsilon=1e-5)
        return g.op("Add", [x, linear(g.op("Relu", [h]), prefix + ".w2", prefix + ".b2")])

    x0, x1 = encode("kpts0", "desc0"), encode("kpts1", "desc1")
    for block in ("self", "cross"):
        q0, q1 = linear(x0, block + ".wq"), linear(x1, block + ".wq")
        v0, v1 = linear(x0, block + ".wv"), linear(x1, block + ".wv")
        if block == "self":
            m0, m1 = attend(q0, q0, v0), attend(q1, q1, v1)
        else:
            m0, m1 = attend(q0, q1, v1), attend(q1, q0, v0)
        m0, m1 = linear(m0, block + ".wo"), linear(m1, block + ".wo")
        x0, x1 = ffn(block + ".ffn", x0, m0), ffn(block + ".ffn", x1, m1)
    scale = g.const(d ** 0.25)
    md0 = g.op("Div", [linear(x0, "final.w", "final.b"), scale])
    md1 = g.op("Div", [linear(x1, "final.w", "final.b"), scale])
    sim = g.op("MatMul", [md0, g.op("Transpose", [md1], perm=[0, 2, 1])])  # [1,N,M]
    z0 = linear(x0, "match.w", "match.b")  # [1,N,1]
    z1 = linear(x1, "match.w", "match.b")  # [1,M,1]
    ls0 = g.op("Neg", [g.op("Softplus", [g.op("Neg", [z0])])])
    ls1 = g.op("Transpose", [g.op("Neg", [g.op("Softplus", [g.op("Neg", [z1])])])], perm=[0, 2, 1])
    scores = g.op("Add", [g.op("Add", [g.op("LogSoftmax", [sim], axis=2), g.op("LogSoftmax", [sim], axis=1)]),
                          g.op("Add", [ls0, ls1])])
    # filter_matches: argmax both ways, mutual check, threshold.
    max0 = g.op("ReduceMax", [scores], axes=[2], keepdims=0)  # [1,N]
    m0 = g.op("ArgMax", [scores], axis=2, keepdims=0)  # [1,N]
    m1 = g.op("ArgMax", [scores], axis=1, keepdims=0)  # [1,M]
    n = g.op("Squeeze", [g.op("Slice", [g.op("Shape", ["kpts0"]), g.const([1], i64), g.const([2], i64)]),
                         g.const([0], i64)])
    arange = g.op("Unsqueeze", [g.op("Range", [g.const(0, i64), n, g.const(1, i64)]), g.const([0], i64)])
    mutual = g.op("Equal", [arange, g.op("GatherElements", [m1, m0], axis=1)])
    mscores = g.op("Where", [mutual, g.op("Exp", [max0]), g.const(0.0)])  # [1,N]
    valid = g.op("Greater", [mscores, g.const(MATCH_THRESHOLD)])
    idx0 = g.op("Gather", [g.op("NonZero", [valid]), g.const(1, i64)], axis=0)  # [K]
    idx1 = g.op("Gather", [g.op("Squeeze", [m0, g.const([0], i64)]), idx0], axis=0)
    g.op("Concat", [g.op("Unsqueeze", [idx0, g.const([1], i64)]), g.op("Unsqueeze", [idx1, g.const([1], i64)])],
         outputs=["matches0"], axis=1)
    g.op("Gather", [g.op("Squeeze", [mscores, g.const([0], i64)]), idx0], outputs=["mscores0"], axis=0)
    f = TensorProto.FLOAT
    return g.model(
        name,
        [helper.make_tensor_value_info("kpts0", f, [1, "num_keypoints0", 2]),
         helper.make_tensor_value_info("kpts1", f, [1, "num_keypoints1", 2]),
         helper.make_tensor_value_info("desc0", f, [1, "num_keypoints0", d]),
         helper.make_tensor_value_info("desc1", f, [1, "num_keypoints1", d])],
        [helper.make_tensor_value_info("matches0", TensorProto.INT64, ["num_matches0", 2]),
         helper.make_tensor_value_info("mscores0", f, ["num_matches0"])],
        doc)


# ---- test inputs and stability checks --------------------------------------------------------------

def test_image(rng, h, w):
    """A deterministic textured grey image: smooth shading plus rectangles and discs."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    img = 90 + 40 * np.sin(xx / 13.0) * np.cos(yy / 17.0)
    for _ in range(14):
        x0, y0 = rng.integers(0, w - 8), rng.integers(0, h - 8)
        x1, y1 = x0 + rng.integers(6, 40), y0 + rng.integers(6, 30)
        img[y0:y1, x0:x1] = rng.uniform(0, 255)
    for _ in range(10):
        cx, cy, r = rng.uniform(0, w), rng.uniform(0, h), rng.uniform(3, 14)
        img[(xx - cx) ** 2 + (yy - cy) ** 2 < r * r] = rng.uniform(0, 255)
    img += rng.normal(0, 6, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def image_to_float(img_u8):
    return img_u8.astype(np.float32) / np.float32(255.0)  # The plugin divides by 255 too.


def choose_threshold(scores_after_nms):
    """A threshold with a wide gap to the nearest candidate score (about the 40th percentile)."""
    cand = np.sort(scores_after_nms[scores_after_nms > 0])
    i = int(0.4 * len(cand))
    gaps = np.diff(cand[max(i - 20, 0):i + 20])
    j = max(i - 20, 0) + int(np.argmax(gaps))
    return float((cand[j] + cand[j + 1]) / 2)


def check_superpoint_stable(semi, threshold, kp_ref, rng):
    for _ in range(6):
        noisy = semi * (1 + 1e-5 * rng.standard_normal(semi.shape))
        kp, _ = select_keypoints(score_map(noisy), threshold, MAX_KEYPOINTS)
        if kp.shape != kp_ref.shape or not np.array_equal(kp, kp_ref):
            return False
    return True


def check_matches_stable(scores, matches_ref, rng):
    spread = np.abs(scores[np.isfinite(scores)]).max()
    for _ in range(6):
        noisy = scores + 1e-5 * spread * rng.standard_normal(scores.shape)
        m, _ = filter_matches(noisy, MATCH_THRESHOLD)
        if m.shape != matches_ref.shape or not np.array_equal(m, matches_ref):
            return False
    return True


def matcher_inputs(rng, n, m_extra, width, height, noise):
    """Keypoints and descriptors of image 0; image 1 = a permuted noisy subset plus distractors."""
    kpts0 = np.stack([rng.integers(0, width, n), rng.integers(0, height, n)], 1).astype(np.float32)
    desc0 = l2_normalise(rng.standard_normal((n, DESC_DIM)), 1).astype(np.float32)
    keep = rng.permutation(n)[: (3 * n) // 4]
    kpts1 = kpts0[keep] + rng.normal(0, 1.5, (len(keep), 2)).astype(np.float32)
    desc1 = l2_normalise(desc0[keep] + noise * rng.standard_normal((len(keep), DESC_DIM)), 1)
    kpts1 = np.concatenate([kpts1, np.stack([rng.uniform(0, width, m_extra), rng.uniform(0, height, m_extra)], 1)])
    desc1 = np.concatenate([desc1, l2_normalise(rng.standard_normal((m_extra, DESC_DIM)), 1)])
    perm = rng.permutation(len(kpts1))
    return kpts0, kpts1[perm].astype(np.float32), desc0, desc1[perm].astype(np.float32)


# ---- main ------------------------------------------------------------------------------------------

class Writer:
    def __init__(self, out):
        self.out = out
        self.manifest = {"tensors": {}, "models": {}, "parameters": {}}
        os.makedirs(os.path.join(out, "golden"), exist_ok=True)

    def tensor(self, name, array, dtype):
        a = np.ascontiguousarray(np.asarray(array).astype(dtype))
        rel = "golden/%s.bin" % name
        a.astype(a.dtype.newbyteorder("<")).tofile(os.path.join(self.out, rel))
        self.manifest["tensors"][name] = {"file": rel, "dtype": np.dtype(dtype).name, "shape": list(a.shape)}

    def model(self, key, model):
        path = "%s.onnx" % key
        onnx.save(model, os.path.join(self.out, path))
        self.manifest["models"][key] = path

    def finish(self):
        tmp = os.path.join(self.out, "manifest.json.tmp")
        with open(tmp, "w") as f:
            json.dump(self.manifest, f, indent=2, sort_keys=True)
        os.replace(tmp, os.path.join(self.out, "manifest.json"))  # Written last: marks completeness.


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, help="output folder (created)")
    parser.add_argument("--seed", type=int, default=20240607)
    args = parser.parse_args()
    w = Writer(args.out)
    seed = args.seed

    # SuperPoint: find the first seed (from --seed on) whose discrete decisions are stable.
    for attempt in range(20):
        rng = np.random.default_rng(seed + attempt)
        sp = superpoint_weights(rng)
        img = test_image(rng, GOLDEN_HEIGHT, GOLDEN_WIDTH)
        semi, desc = superpoint_heads(sp, image_to_float(img))
        s = simple_nms(score_map(semi), NMS_RADIUS)
        b = REMOVE_BORDERS
        s[:b, :], s[-b:, :], s[:, :b], s[:, -b:] = -1, -1, -1, -1
        threshold = choose_threshold(s)
        semi, desc, kp, sc, ds = superpoint_reference(sp, image_to_float(img), threshold)
        if len(kp) >= 20 and check_superpoint_stable(semi, threshold, kp, np.random.default_rng(attempt)):
            break
    else:
        sys.exit("export_test_models: no stable SuperPoint test configuration found")
    w.manifest["parameters"]["superpoint"] = {
        "seed": seed + attempt, "detection_threshold": threshold, "nms_radius": NMS_RADIUS,
        "remove_borders": REMOVE_BORDERS, "max_keypoints": MAX_KEYPOINTS, "cell": CELL}
    w.model("superpoint_end2end", superpoint_end2end_model(sp, threshold))
    w.model("superpoint_raw", superpoint_raw_model(sp))
    w.tensor("sp_image_u8", img, np.uint8)
    w.tensor("sp_semi", semi[None], np.float32)
    w.tensor("sp_desc", desc[None], np.float32)
    w.tensor("sp_keypoints", kp[None], np.int64)
    w.tensor("sp_scores", sc[None], np.float32)
    w.tensor("sp_descriptors", ds[None], np.float32)

    # LightGlue-shaped matchers.
    lw, lh = 640, 480
    for attempt in range(20):
        rng = np.random.default_rng(seed + 1000 + attempt)
        lg = lightglue_weights(rng, identity=False)
        kpts0, kpts1, desc0, desc1 = matcher_inputs(rng, 96, 24, lw, lh, noise=0.1)
        n0, n1 = normalise_keypoints(kpts0, lw, lh), normalise_keypoints(kpts1, lw, lh)
        scores = lightglue_scores(lg, n0, n1, desc0, desc1)
        matches, mscores = filter_matches(scores, MATCH_THRESHOLD)
        if len(matches) >= 10 and check_matches_stable(scores, matches, np.random.default_rng(attempt)):
            break
    else:
        sys.exit("export_test_models: no stable LightGlue test configuration found")
    w.manifest["parameters"]["lightglue"] = {
        "seed": seed + 1000 + attempt, "filter_threshold": MATCH_THRESHOLD, "image_width": lw,
        "image_height": lh, "identity_gain": IDENTITY_GAIN,
        "identity_matchability_bias": IDENTITY_MATCHABILITY_BIAS}
    w.model("lightglue_random", lightglue_model(
        lg, "lightglue_random", "LightGlue-shaped matcher with seeded random weights (Cairn test model)"))
    w.model("lightglue_identity", lightglue_model(
        lightglue_weights(np.random.default_rng(seed + 2000), identity=True), "lightglue_identity",
        "LightGlue-shaped identity matcher: residual branches zero, final projection scaled identity"))
    w.tensor("lg_kpts0_pixels", kpts0[None], np.float32)
    w.tensor("lg_kpts1_pixels", kpts1[None], np.float32)
    w.tensor("lg_kpts0", n0[None], np.float32)
    w.tensor("lg_kpts1", n1[None], np.float32)
    w.tensor("lg_desc0", desc0[None], np.float32)
    w.tensor("lg_desc1", desc1[None], np.float32)
    w.tensor("lg_matches0", matches, np.int64)
    w.tensor("lg_mscores0", mscores, np.float32)
    w.finish()
    print("export_test_models: wrote %d models, %d golden tensors to %s (%d keypoints, %d matches)"
          % (len(w.manifest["models"]), len(w.manifest["tensors"]), args.out, len(kp), len(matches)))


if __name__ == "__main__":
    main()
