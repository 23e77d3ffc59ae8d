#!/usr/bin/python3
"""Quantises a SuperPoint or LightGlue ONNX model to int8, keeping its interface.

The output model has exactly the input and output names, shapes and element types of the input
model, so the superpoint_lightglue plugin loads it unchanged (only the config's model path
changes). Two rewrites, each applied where the graph has the nodes (docs/superpoint_lightglue.md):

  Conv with a constant weight (SuperPoint's VGG encoder and heads): STATIC quantisation in QDQ
    form. Activations uint8 (per tensor, ranges calibrated on images), weights int8 per output
    channel, symmetric; bias int32 with scale = s_input * s_weight[o] (what ONNX Runtime's
    QDQ -> QLinearConv fusion needs). A Relu that is a Conv's only consumer is absorbed by the
    Conv's output QuantizeLinear (zero point 0 clamps at 0, exactly); MaxPool runs between a
    DequantizeLinear and a QuantizeLinear with the same parameters (ORT runs it on uint8). Convs
    whose output leaves the feature extractor (the 1x1 heads producing semi/desc, ~1.5% of the
    MACs) keep fp32 weights and output: their quantised input is dequantised.
  MatMul with a constant 2-D weight (LightGlue's projections and MLPs; Gemm too): DYNAMIC
    quantisation with the com.microsoft contrib op DynamicQuantizeMatMul (activation quantised
    to uint8 per call, weight int8 per output column, symmetric; a following Add of a constant
    [N] bias is folded into the op). MatMuls of two activations (attention) stay fp32.

Calibration: a forward pass (torch.nn.functional when torch is importable, else numpy) over the
ops feeding the Conv nodes (Conv, Relu, MaxPool, Identity, elementwise ops with constants) on the
calibration images given with --calibration (PNG/JPEG files or folders of them; default: images
generated deterministically here, so CI works offline), resized to --calibration-size. Range of
each activation: --range percentile (default, --percentile 99.99 of the values per image,
averaged over images) or minmax. The model input `image` of the plugin is u8/255 in [0,1]; its
range is taken as exactly [0,1] (scale 1/255, zero point 0: lossless for 8-bit images).

ONNX Runtime runs the result with its u8s8 kernels (uint8 activations x int8 weights); on x86 with
AVX-512 VNNI or AVX-VNNI that is exact int32 accumulation and the fastest variant measured (s8s8
activations were 1.4x slower here). On x86 WITHOUT VNNI (AVX2, plain AVX-512) those kernels add
pairs of products in int16 with saturation: pass --reduce-range (7-bit weights) there.

Needs numpy and onnx (Debian python3-numpy, python3-onnx); PIL (python3-pil) only to read image
files; torch only to calibrate faster. Never overwrites its input; refuses an existing output
unless --force.

  /usr/bin/python3 scripts/quantize_onnx.py superpoint_v1.onnx superpoint_v1_int8.onnx \\
      --calibration /path/to/frames/ --calibration-size 400x300
  /usr/bin/python3 scripts/quantize_onnx.py superpoint_lightglue.onnx lightglue_int8.onnx
"""

import argparse
import glob
import os
import sys

import numpy as np

try:
    import onnx
    from onnx import helper, numpy_helper
except ImportError:  # pragma: no cover
    sys.exit("quantize_onnx: the onnx Python package is missing (Debian: apt-get install python3-onnx)")

torch = F = None  # imported by calibrate() when available (slow to import, optional)


def import_torch():
    global torch, F
    try:
        import torch as t
        import torch.nn.functional as f
        torch, F = t, f
        torch.set_num_threads(min(2, torch.get_num_threads()))
    except Exception:  # pragma: no cover - optional
        torch = F = None

MS_DOMAIN = "com.microsoft"
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".pgm", ".bmp")


class QuantizeError(Exception):
    pass


# ---- graph helpers ---------------------------------------------------------------------------------

class GraphIndex:
    """Producers, consumers and constant values of a graph (initializers, Constant, Identity)."""

    def __init__(self, model, path):
        self.path = path
        self.graph = model.graph
        self.inits = {t.name: t for t in self.graph.initializer}
        self.producer = {}
        self.consumers = {}
        for node in self.graph.node:
            for o in node.output:
                self.producer[o] = node
            for i in node.input:
                self.consumers.setdefault(i, []).append(node)
        self.graph_outputs = {o.name for o in self.graph.output}
        self._const_cache = {}

    def root(self, name):
        """The tensor an Identity chain starts from (shared weights are Identity copies)."""
        while name in self.producer and self.producer[name].op_type == "Identity":
            name = self.producer[name].input[0]
        return name

    def const(self, name):
        """The numpy value of a constant tensor (initializer, Constant node, Identity or Transpose of
        a constant), or None."""
        if name in self._const_cache:
            return self._const_cache[name]
        value = None
        if name in self.inits:
            value = numpy_helper.to_array(self.inits[name])
        elif name in self.producer:
            node = self.producer[name]
            if node.op_type == "Constant":
                for a in node.attribute:
                    if a.name == "value":
                        value = numpy_helper.to_array(a.t)
            elif node.op_type == "Identity":
                value = self.const(node.input[0])
            elif node.op_type == "Transpose":
                v = self.const(node.input[0])
                if v is not None:
                    perm = attr(node, "perm", None)
                    value = np.transpose(v, perm)
        self._const_cache[name] = value
        return value


def attr(node, name, default):
    for a in node.attribute:
        if a.name == name:
            return helper.get_attribute_value(a)
    return default


def node_label(node):
    return "%s node '%s'" % (node.op_type, node.name or "<unnamed>:" + ",".join(node.output))


# ---- calibration forward pass ---------------------------------------------------------------------

def conv2d(x, w, b, node):
    """x [1,C,H,W] float32; ONNX Conv attributes of node."""
    strides = attr(node, "strides", [1, 1])
    pads = attr(node, "pads", [0, 0, 0, 0])
    dil = attr(node, "dilations", [1, 1])
    group = attr(node, "group", 1)
    if attr(node, "auto_pad", b"NOTSET") not in (b"NOTSET", "NOTSET"):
        raise QuantizeError("%s: auto_pad is not supported by the calibration pass" % node_label(node))
    if len(pads) != 4 or pads[0] != pads[2] or pads[1] != pads[3]:
        x = np.pad(x, ((0, 0), (0, 0), (pads[0], pads[2]), (pads[1], pads[3])))
        pads = [0, 0, 0, 0]
    if torch is not None:
        with torch.no_grad():
            y = F.conv2d(torch.from_numpy(np.ascontiguousarray(x)), torch.from_numpy(w),
                         None if b is None else torch.from_numpy(b), stride=tuple(strides),
                         padding=(pads[0], pads[1]), dilation=tuple(dil), groups=group)
        return y.numpy()
    if group != 1 or dil != [1, 1]:
        raise QuantizeError("%s: groups/dilations need torch for calibration" % node_label(node))
    _, c, h, wd = x.shape
    o, _, kh, kw = w.shape
    xp = np.pad(x[0], ((0, 0), (pads[0], pads[0]), (pads[1], pads[1])))
    ho = (h + 2 * pads[0] - kh) // strides[0] + 1
    wo = (wd + 2 * pads[1] - kw) // strides[1] + 1
    wm = w.reshape(o, -1)
    out = np.empty((o, ho, wo), np.float32)
    rows = max(1, (1 << 24) // max(1, c * kh * kw * wo))  # im2col in chunks of ~64 MB
    for r0 in range(0, ho, rows):
        r1 = min(ho, r0 + rows)
        cols = np.empty((c, kh, kw, r1 - r0, wo), np.float32)
        for i in range(kh):
            for j in range(kw):
                ys = r0 * strides[0] + i
                cols[:, i, j] = xp[:, ys:ys + (r1 - r0 - 1) * strides[0] + 1:strides[0],
                                   j:j + (wo - 1) * strides[1] + 1:strides[1]]
        out[:, r0:r1] = (wm @ cols.reshape(c * kh * kw, -1)).reshape(o, r1 - r0, wo)
    if b is not None:
        out += b[:, None, None]
    return out[None]


def maxpool(x, node):
    k = attr(node, "kernel_shape", None)
    s = attr(node, "strides", [1, 1])
    p = attr(node, "pads", [0, 0, 0, 0])
    if attr(node, "ceil_mode", 0) or attr(node, "dilations", [1, 1]) != [1, 1]:
        raise QuantizeError("%s: ceil_mode/dilations are not supported by the calibration pass"
                            % node_label(node))
    if torch is not None and p[0] == p[2] and p[1] == p[3]:
        with torch.no_grad():
            return F.max_pool2d(torch.from_numpy(np.ascontiguousarray(x)), tuple(k), tuple(s),
                                (p[0], p[1])).numpy()
    xp = np.pad(x, ((0, 0), (0, 0), (p[0], p[2]), (p[1], p[3])), constant_values=-np.inf)
    ho = (xp.shape[2] - k[0]) // s[0] + 1
    wo = (xp.shape[3] - k[1]) // s[1] + 1
    out = np.full(x.shape[:2] + (ho, wo), -np.inf, np.float32)
    for i in range(k[0]):
        for j in range(k[1]):
            out = np.maximum(out, xp[:, :, i:i + (ho - 1) * s[0] + 1:s[0], j:j + (wo - 1) * s[1] + 1:s[1]])
    return out


ELEMENTWISE = {"Add": np.add, "Sub": np.subtract, "Mul": np.multiply, "Div": np.divide}


def forward(index, needed, feeds):
    """Evaluates the nodes in `needed` (topological order) on feeds; returns every tensor value."""
    values = dict(feeds)

    def get(name, node):
        if name in values:
            return values[name]
        c = index.const(name)
        if c is None:
            raise QuantizeError("%s: %s: input '%s' is neither computed nor constant"
                                % (index.path, node_label(node), name))
        return c

    for node in needed:
        op = node.op_type
        if op == "Conv":
            b = get(node.input[2], node) if len(node.input) > 2 and node.input[2] else None
            y = conv2d(get(node.input[0], node).astype(np.float32),
                       get(node.input[1], node).astype(np.float32),
                       None if b is None else b.astype(np.float32), node)
        elif op == "Relu":
            y = np.maximum(get(node.input[0], node), 0)
        elif op == "MaxPool":
            y = maxpool(get(node.input[0], node), node)
        elif op == "Identity":
            y = get(node.input[0], node)
        elif op == "Constant":
            continue
        elif op in ELEMENTWISE:
            y = ELEMENTWISE[op](get(node.input[0], node), get(node.input[1], node)).astype(np.float32)
        elif op == "Clip":
            lo = get(node.input[1], node) if len(node.input) > 1 and node.input[1] else -np.inf
            hi = get(node.input[2], node) if len(node.input) > 2 and node.input[2] else np.inf
            y = np.clip(get(node.input[0], node), lo, hi)
        else:
            raise QuantizeError(
                "%s: %s feeds a Conv but the calibration pass supports only Conv, Relu, MaxPool, "
                "Identity, Clip, Add/Sub/Mul/Div" % (index.path, node_label(node)))
        values[node.output[0]] = y
    return values


def ancestors_in_order(index, targets):
    """Nodes needed to compute the tensors `targets`, in graph (topological) order."""
    need = set()
    stack = list(targets)
    while stack:
        t = stack.pop()
        node = index.producer.get(t)
        if node is None or id(node) in need:
            continue
        if node.op_type in ("Constant",) or index.const(t) is not None:
            continue
        need.add(id(node))
        stack.extend(i for i in node.input if i)
    return [n for n in index.graph.node if id(n) in need]


# ---- calibration images ---------------------------------------------------------------------------

def synthetic_images(count, width, height):
    """Deterministic textured grey images (shading, rectangles, discs, noise) in [0,255]."""
    rng = np.random.default_rng(1234)
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float64)
    out = []
    for _ in range(count):
        img = 110 + 50 * np.sin(xx / rng.uniform(8, 30)) * np.cos(yy / rng.uniform(8, 30))
        for _ in range(40):
            x0, y0 = rng.integers(0, width - 4), rng.integers(0, height - 4)
            img[y0:y0 + rng.integers(4, width // 5), x0:x0 + rng.integers(4, width // 5)] = rng.uniform(0, 255)
        for _ in range(30):
            cx, cy, r = rng.uniform(0, width), rng.uniform(0, height), rng.uniform(2, width / 20)
            img[(xx - cx) ** 2 + (yy - cy) ** 2 < r * r] = rng.uniform(0, 255)
        img += rng.normal(0, 5, img.shape)
        out.append(np.clip(np.round(img), 0, 255).astype(np.uint8))
    return out


def load_images(paths, width, height, limit):
    try:
        from PIL import Image
    except ImportError:
        raise QuantizeError("reading calibration images needs PIL (Debian: apt-get install python3-pil)")
    files = []
    for p in paths:
        if os.path.isdir(p):
            found = sorted(f for f in glob.glob(os.path.join(p, "*")) if f.lower().endswith(IMAGE_EXTENSIONS))
            if not found:
                raise QuantizeError("calibration folder %s holds no image (%s)" % (p, ", ".join(IMAGE_EXTENSIONS)))
            files.extend(found)
        elif os.path.isfile(p):
            files.append(p)
        else:
            raise QuantizeError("calibration image %s: no such file or folder" % p)
    if limit and len(files) > limit:  # Evenly spread over the sequence.
        files = [files[int((i + 0.5) * len(files) / limit)] for i in range(limit)]
    out = []
    for f in files:
        try:
            img = Image.open(f).convert("L")
        except Exception as e:
            raise QuantizeError("calibration image %s: cannot read it (%s)" % (f, e))
        if width and height:
            img = img.resize((width, height), Image.BILINEAR)
        out.append(np.asarray(img, dtype=np.uint8))
    return out


# ---- quantisation ---------------------------------------------------------------------------------

def activation_range(samples, method, percentile):
    """samples: list of arrays (one per image) -> (lo, hi) including 0."""
    if method == "minmax":
        lo = min(float(s.min()) for s in samples)
        hi = max(float(s.max()) for s in samples)
    else:
        los, his = [], []
        for s in samples:
            flat = s.ravel()
            his.append(float(np.percentile(flat, percentile)))
            los.append(float(np.percentile(flat, 100.0 - percentile)))
        lo, hi = float(np.mean(los)), float(np.mean(his))
    return min(lo, 0.0), max(hi, 0.0)


def uint8_params(lo, hi):
    """Asymmetric uint8 with 0 exactly representable."""
    if hi - lo < 1e-12:
        hi = lo + 1e-6
    scale = (hi - lo) / 255.0
    zp = int(np.clip(np.round(-lo / scale), 0, 255))
    return np.float32(scale), np.uint8(zp)


class Rewriter:
    def __init__(self, model, path):
        self.model = model
        self.index = GraphIndex(model, path)
        self.new_inits = []
        self.count = 0
        self.names = {t.name for t in model.graph.initializer}
        for n in model.graph.node:
            self.names.update(n.output)
        self.names.update(i.name for i in model.graph.input)

    def fresh(self, base):
        self.count += 1
        name = "%s_q%d" % (base, self.count)
        while name in self.names:
            self.count += 1
            name = "%s_q%d" % (base, self.count)
        self.names.add(name)
        return name

    def init(self, base, array):
        name = self.fresh(base)
        self.new_inits.append(numpy_helper.from_array(array, name))
        return name


def quantise_convs(rw, calib_images, args, log):
    """QDQ rewrite of every Conv with a constant 4-D weight. Returns the number of Convs fused."""
    index = rw.index
    graph = rw.model.graph
    convs = [n for n in graph.node if n.op_type == "Conv" and index.const(n.input[1]) is not None
             and index.const(n.input[1]).ndim == 4]
    if not convs:
        return 0
    graph_inputs = {i.name for i in graph.input}

    def sole_relu(t):
        cons = index.consumers.get(t, [])
        if len(cons) == 1 and cons[0].op_type == "Relu" and t not in index.graph_outputs:
            return cons[0]
        return None

    def feeds_only_features(t):
        """True when t goes only to Conv/MaxPool nodes whose results stay inside the encoder."""
        if t in index.graph_outputs:
            return False
        cons = index.consumers.get(t, [])
        if not cons:
            return False
        for c in cons:
            if c.op_type == "Conv" and c in convs and c.input[0] == t:
                continue
            if c.op_type == "MaxPool" and len(c.output) == 1 and feeds_only_features(c.output[0]):
                continue
            return False
        return True

    # Which convs get a quantised output (fused to QLinearConv), and the tensor carrying it.
    conv_out = {}  # conv name/id -> (tensor after optional relu, relu node or None)
    for c in convs:
        relu = sole_relu(c.output[0])
        t = relu.output[0] if relu is not None else c.output[0]
        conv_out[id(c)] = (t, relu, feeds_only_features(t))

    # Tensors whose range is needed: every Conv data input, every fused Conv's (post-relu) output.
    range_tensors = []
    for c in convs:
        if c.input[0] not in range_tensors:
            range_tensors.append(c.input[0])
    for c in convs:
        t, _, fused = conv_out[id(c)]
        if fused and t not in range_tensors:
            range_tensors.append(t)

    # Calibration forward pass.
    import_torch()
    needed = ancestors_in_order(index, range_tensors)
    inputs_needed = sorted({i for n in needed for i in n.input if i in graph_inputs} |
                           {t for t in range_tensors if t in graph_inputs})
    if inputs_needed != ["image"] and len(inputs_needed) != 1:
        raise QuantizeError("%s: the Convs depend on inputs %s; calibration feeds one image input"
                            % (index.path, inputs_needed))
    image_input = inputs_needed[0]
    samples = {t: [] for t in range_tensors}
    for k, img in enumerate(calib_images):
        x = (img.astype(np.float32) / np.float32(255.0))[None, None]
        values = forward(index, needed, {image_input: x})
        for t in range_tensors:
            samples[t].append(values[t])
        log("  calibration image %d/%d (%dx%d)" % (k + 1, len(calib_images), img.shape[1], img.shape[0]))

    qparams = {}
    for t in range_tensors:
        if t == image_input and args.image_range == "unit":
            qparams[t] = (np.float32(1.0 / 255.0), np.uint8(0))
            continue
        lo, hi = activation_range(samples[t], args.range, args.percentile)
        qparams[t] = uint8_params(lo, hi)
    del samples

    # Q/DQ pair per quantised tensor: consumers of t read DQ(Q(t)).
    dq_of = {}
    new_nodes_after = {}  # id(node) -> list of nodes to emit after it
    head_nodes = []  # for tensors that are graph inputs

    def qdq(t, params, after, q_input=None):
        """Emits Q(q_input or t) -> DQ named t_dq; returns the DQ tensor name."""
        scale, zp = params
        s = rw.init(t + "_scale", np.array(scale, np.float32))
        z = rw.init(t + "_zero_point", np.array(zp, np.uint8))
        q = rw.fresh(t + "_quantized")
        dq = rw.fresh(t + "_dequantized")
        nodes = [helper.make_node("QuantizeLinear", [q_input or t, s, z], [q], name=rw.fresh(t + "_Q")),
                 helper.make_node("DequantizeLinear", [q, s, z], [dq], name=rw.fresh(t + "_DQ"))]
        if after is None:
            head_nodes.extend(nodes)
        else:
            new_nodes_after.setdefault(id(after), []).extend(nodes)
        return dq

    removed = set()
    rename = {}  # consumer input renames: (id(node), input index) -> new name

    # Fused convs: Q right after the Conv (relu absorbed), MaxPools with unchanged parameters.
    for c in convs:
        t, relu, fused = conv_out[id(c)]
        if not fused:
            continue
        params = qparams[t]
        if relu is not None:
            if params[1] != 0:  # A post-relu range starts at 0.
                raise QuantizeError("%s: %s: post-Relu range has zero point %d" % (index.path, node_label(c), params[1]))
            removed.add(id(relu))
        dq_of[t] = qdq(t, params, c, q_input=c.output[0])

        def propagate(tensor, params):
            for cons in index.consumers.get(tensor, []):
                if cons.op_type == "MaxPool":
                    out = cons.output[0]
                    qparams[out] = params
                    dq_of[out] = qdq(out, params, cons)
                    propagate(out, params)
        propagate(t, params)
    for c in convs:
        t, relu, fused = conv_out[id(c)]
        if fused:
            for cons in index.consumers.get(t, []):
                for k, i in enumerate(cons.input):
                    if i == t:
                        rename[(id(cons), k)] = dq_of[t]
    for t, dq in list(dq_of.items()):
        for cons in index.consumers.get(t, []):
            if cons.op_type == "MaxPool" and t in qparams:
                rename[(id(cons), 0)] = dq

    # Other Conv inputs (the image, tensors from other ops): Q/DQ after their producer.
    for c in convs:
        x = c.input[0]
        if x not in dq_of:
            producer = None if x in graph_inputs else index.producer.get(x)
            dq_of[x] = qdq(x, qparams[x], producer)
            for cons in index.consumers.get(x, []):
                if cons in convs and cons.input[0] == x:
                    rename[(id(cons), 0)] = dq_of[x]
    # Weights and biases of every conv whose input is quantised.
    fused_count = 0
    for c in convs:
        x = c.input[0]
        if x not in dq_of:
            raise QuantizeError("%s: %s: its input '%s' could not be quantised" % (index.path, node_label(c), x))
        if not conv_out[id(c)][2]:
            # A head: ORT cannot fuse a Conv without an output QuantizeLinear, so it stays an fp32
            # Conv (fp32 weights) reading the dequantised input.
            c.input[0] = dq_of[x]
            continue
        s_x = float(qparams[x][0])
        w = index.const(c.input[1]).astype(np.float32)
        o = w.shape[0]
        amax = np.abs(w.reshape(o, -1)).max(axis=1)
        qmax = args.weight_qmax
        s_w = np.where(amax > 0, amax / qmax, 1.0).astype(np.float32)
        wq = np.clip(np.round(w / s_w[:, None, None, None]), -qmax, qmax).astype(np.int8)
        base = c.name or c.output[0]
        wq_n = rw.init(base + "_weight_int8", wq)
        ws_n = rw.init(base + "_weight_scale", s_w)
        wz_n = rw.init(base + "_weight_zero_point", np.zeros(o, np.int8))
        wdq = rw.fresh(base + "_weight_dequantized")
        pre = [helper.make_node("DequantizeLinear", [wq_n, ws_n, wz_n], [wdq], axis=0, name=rw.fresh(base + "_weight_DQ"))]
        inputs = [dq_of[x], wdq]
        if len(c.input) > 2 and c.input[2]:
            b = index.const(c.input[2])
            if b is None:
                raise QuantizeError("%s: %s: bias '%s' is not constant" % (index.path, node_label(c), c.input[2]))
            bs = (s_x * s_w.astype(np.float64)).astype(np.float32)
            bq = np.clip(np.round(b.astype(np.float64) / bs), -2 ** 31, 2 ** 31 - 1).astype(np.int32)
            bq_n = rw.init(base + "_bias_int32", bq)
            bs_n = rw.init(base + "_bias_scale", bs)
            bz_n = rw.init(base + "_bias_zero_point", np.zeros(o, np.int32))
            bdq = rw.fresh(base + "_bias_dequantized")
            pre.append(helper.make_node("DequantizeLinear", [bq_n, bs_n, bz_n], [bdq], axis=0,
                                        name=rw.fresh(base + "_bias_DQ")))
            inputs.append(bdq)
        new_nodes_after.setdefault(("before", id(c)), []).extend(pre)
        c.input[:] = inputs
        fused_count += 1
    # Convs with a fused output: relu removed, consumers read the DQ.
    new_nodes = list(head_nodes)
    for n in graph.node:
        if id(n) in removed:
            continue
        new_nodes.extend(new_nodes_after.get(("before", id(n)), []))
        for k in range(len(n.input)):
            if (id(n), k) in rename:
                n.input[k] = rename[(id(n), k)]
        new_nodes.append(n)
        new_nodes.extend(new_nodes_after.get(id(n), []))
    # The Relu outputs that were removed: their name now is a DQ output; graph outputs are never
    # removed (sole_relu excludes them), so nothing else refers to them.
    del graph.node[:]
    graph.node.extend(new_nodes)
    log("  Conv: %d of %d quantised (QDQ -> QLinearConv), %d Relu absorbed; %d heads stay fp32 on the "
        "dequantised input" % (fused_count, len(convs), len(removed), len(convs) - fused_count))
    for t in range_tensors:
        s, z = qparams[t]
        log("    %-40s scale %.6g zero point %d (range %.4g .. %.4g)"
            % (t[:40], s, z, 0.0 - float(z) * s + 0.0, (255 - float(z)) * s))
    return len(convs)


def quantise_matmuls(rw, qmax, log):
    """DynamicQuantizeMatMul for every MatMul/Gemm with a constant 2-D weight."""
    index = rw.index
    graph = rw.model.graph
    count = 0
    removed = set()
    replace = {}
    cache = {}
    for n in graph.node:
        if n.op_type == "MatMul":
            w = index.const(n.input[1])
            if w is None or w.ndim != 2 or index.const(n.input[0]) is not None:
                continue
            bias_name, out = None, n.output[0]
        elif n.op_type == "Gemm":
            w = index.const(n.input[1])
            if w is None or w.ndim != 2 or attr(n, "transA", 0) or attr(n, "alpha", 1.0) != 1.0 \
                    or attr(n, "beta", 1.0) != 1.0:
                continue
            if attr(n, "transB", 0):
                w = w.T
            bias_name, out = (n.input[2] if len(n.input) > 2 and n.input[2] else None), n.output[0]
            if bias_name is not None:
                b = index.const(bias_name)
                if b is None or b.size != w.shape[1]:
                    continue
        else:
            continue
        if w.dtype != np.float32:
            continue
        nodes_removed = [n]
        if n.op_type == "MatMul":
            cons = index.consumers.get(out, [])
            if len(cons) == 1 and cons[0].op_type == "Add" and out not in index.graph_outputs:
                add = cons[0]
                other = add.input[1] if add.input[0] == out else add.input[0]
                b = index.const(other)
                if b is not None and b.dtype == np.float32 and b.shape == (w.shape[1],):
                    bias_name, out = other, add.output[0]
                    nodes_removed.append(add)
        key = (index.root(n.input[1]), bool(attr(n, "transB", 0)) if n.op_type == "Gemm" else False)
        if key not in cache:
            amax = np.abs(w).max(axis=0)
            s = np.where(amax > 0, amax / qmax, 1.0).astype(np.float32)
            wq = np.clip(np.round(w / s[None]), -qmax, qmax).astype(np.int8)
            base = n.name or n.output[0]
            cache[key] = (rw.init(base + "_weight_int8", wq), rw.init(base + "_weight_scale", s),
                          rw.init(base + "_weight_zero_point", np.zeros(w.shape[1], np.int8)))
        wq_n, s_n, z_n = cache[key]
        inputs = [n.input[0], wq_n, s_n, z_n] + ([bias_name] if bias_name else [])
        if bias_name and bias_name not in index.inits:  # Constant/Identity: make an initializer
            bias_name = rw.init("bias", index.const(bias_name).astype(np.float32))
            inputs[4] = bias_name
        q = helper.make_node("DynamicQuantizeMatMul", inputs, [out], domain=MS_DOMAIN,
                             name=rw.fresh((n.name or "MatMul") + "_dynamic_int8"))
        replace[id(nodes_removed[-1])] = q
        for r in nodes_removed[:-1]:
            removed.add(id(r))
        count += 1
    if count:
        new_nodes = []
        for n in graph.node:
            if id(n) in removed:
                continue
            new_nodes.append(replace.get(id(n), n))
        del graph.node[:]
        graph.node.extend(new_nodes)
        if not any(o.domain == MS_DOMAIN for o in rw.model.opset_import):
            rw.model.opset_import.append(helper.make_opsetid(MS_DOMAIN, 1))
    n_act = sum(1 for n in graph.node if n.op_type == "MatMul")
    log("  MatMul/Gemm: %d with constant weights -> DynamicQuantizeMatMul (int8 per column); "
        "%d activation x activation MatMuls stay fp32" % (count, n_act))
    return count


def drop_unused_initializers(model):
    # Constant/Identity/Transpose nodes whose outputs are no longer used (folded weights), then the
    # initializers nothing reads.
    changed = True
    while changed:
        changed = False
        used = {i for n in model.graph.node for i in n.input} | {o.name for o in model.graph.output}
        keep_nodes = [n for n in model.graph.node
                      if any(o in used for o in n.output) or n.op_type not in ("Constant", "Identity", "Transpose")]
        if len(keep_nodes) != len(model.graph.node):
            del model.graph.node[:]
            model.graph.node.extend(keep_nodes)
            changed = True
    used = {i for n in model.graph.node for i in n.input} | {o.name for o in model.graph.output}
    keep = [t for t in model.graph.initializer if t.name in used]
    del model.graph.initializer[:]
    model.graph.initializer.extend(keep)


def interface(model):
    def vi(v):
        t = v.type.tensor_type
        dims = [d.dim_param if d.HasField("dim_param") else (d.dim_value if d.HasField("dim_value") else "?")
                for d in t.shape.dim]
        return (v.name, t.elem_type, tuple(dims))
    inits = {t.name for t in model.graph.initializer}
    return ([vi(v) for v in model.graph.input if v.name not in inits], [vi(v) for v in model.graph.output])


def fixed_image_size(model):
    """(W, H) when the (single) 4-D graph input has static spatial dimensions, else None."""
    inits = {t.name for t in model.graph.initializer}
    inputs = [v for v in model.graph.input if v.name not in inits]
    if len(inputs) != 1:
        return None
    dims = inputs[0].type.tensor_type.shape.dim
    if len(dims) != 4 or not all(d.HasField("dim_value") and d.dim_value > 0 for d in dims[2:]):
        return None
    return int(dims[3].dim_value), int(dims[2].dim_value)


def parse_size(text):
    try:
        w, h = text.lower().split("x")
        w, h = int(w), int(h)
        if w < 16 or h < 16:
            raise ValueError
        return w, h
    except ValueError:
        raise argparse.ArgumentTypeError("expected WIDTHxHEIGHT (both >= 16), got %r" % text)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("input", help="fp32 ONNX model (SuperPoint or LightGlue export)")
    p.add_argument("output", help="int8 ONNX model to write (never the input)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    p.add_argument("--calibration", nargs="*", default=[],
                   help="calibration images or folders (default: %d synthetic images)" % 4)
    p.add_argument("--calibration-count", type=int, default=8,
                   help="at most this many calibration images, spread evenly (default 8)")
    p.add_argument("--calibration-size", type=parse_size, default=(400, 300),
                   help="WIDTHxHEIGHT the calibration images are resized to (default 400x300, SL-SLAM's)")
    p.add_argument("--range", choices=["percentile", "minmax"], default="percentile")
    p.add_argument("--percentile", type=float, default=99.99)
    p.add_argument("--image-range", choices=["unit", "calibrated"], default="unit",
                   help="range of the model's image input: unit = exactly [0,1] (default)")
    p.add_argument("--reduce-range", action="store_true",
                   help="7-bit weights ([-63, 63]): for x86 CPUs with AVX2 or AVX-512 but no VNNI, "
                        "where ONNX Runtime's u8s8 kernels can saturate (see --help epilog)")
    p.add_argument("--no-conv", action="store_true", help="leave Conv nodes fp32")
    p.add_argument("--no-matmul", action="store_true", help="leave MatMul/Gemm nodes fp32")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    args.weight_qmax = 63 if args.reduce_range else 127
    log = (lambda *a: None) if args.quiet else (lambda s: print(s, flush=True))
    prog = "quantize_onnx"
    try:
        if not os.path.isfile(args.input):
            raise QuantizeError("%s: no such file" % args.input)
        if os.path.exists(args.output) and os.path.samefile(args.input, args.output) or \
                os.path.abspath(args.input) == os.path.abspath(args.output):
            raise QuantizeError("%s: the output is the input file; refusing to overwrite it" % args.output)
        if os.path.exists(args.output) and not args.force:
            raise QuantizeError("%s: exists; pass --force to overwrite it" % args.output)
        if not 50.0 < args.percentile <= 100.0:
            raise QuantizeError("--percentile must be in (50, 100], got %g" % args.percentile)
        try:
            model = onnx.load(args.input)
        except Exception as e:
            raise QuantizeError("%s: not an ONNX model (%s: %s)" % (args.input, type(e).__name__, str(e)[:200]))
        if len(model.graph.node) == 0:
            raise QuantizeError("%s: not an ONNX model (no graph nodes)" % args.input)
        opset = max([o.version for o in model.opset_import if o.domain in ("", "ai.onnx")] or [0])
        if opset < 13:
            raise QuantizeError("%s: opset %d; per-channel QuantizeLinear/DequantizeLinear need opset >= 13 "
                                "(re-export the model with opset >= 13)" % (args.input, opset))
        if any(n.op_type in ("QuantizeLinear", "DequantizeLinear", "QLinearConv", "DynamicQuantizeMatMul",
                             "MatMulInteger", "ConvInteger") for n in model.graph.node):
            raise QuantizeError("%s: already quantised (has quantisation nodes)" % args.input)
        before = interface(model)
        log("%s: %s (opset %d, %d nodes)" % (prog, args.input, opset, len(model.graph.node)))
        rw = Rewriter(model, args.input)
        n_conv = n_mm = 0
        if not args.no_conv and any(n.op_type == "Conv" for n in model.graph.node):
            w, h = args.calibration_size
            fixed = fixed_image_size(model)
            if fixed and fixed != (w, h):
                log("  the model's image input is fixed at %dx%d: calibrating at that size" % fixed)
                w, h = fixed
            if args.calibration:
                images = load_images(args.calibration, w, h, args.calibration_count)
                log("  calibrating on %d images at %dx%d" % (len(images), w, h))
            else:
                images = synthetic_images(4, w, h)
                log("  calibrating on %d synthetic images at %dx%d (pass --calibration for real frames)"
                    % (len(images), w, h))
            n_conv = quantise_convs(rw, images, args, log)
        if not args.no_matmul:
            rw.index = GraphIndex(model, args.input)
            n_mm = quantise_matmuls(rw, args.weight_qmax, log)
        if n_conv + n_mm == 0:
            raise QuantizeError("%s: nothing to quantise (no Conv or MatMul/Gemm with a constant weight)"
                                % args.input)
        model.graph.initializer.extend(rw.new_inits)
        drop_unused_initializers(model)
        if interface(model) != before:
            raise QuantizeError("%s: internal error: the interface changed" % args.input)
        model.producer_name = "cairn quantize_onnx.py"
        model.doc_string = (model.doc_string + "\n" if model.doc_string else "") + \
            "int8 (scripts/quantize_onnx.py: %d Conv QDQ static, %d MatMul dynamic)" % (n_conv, n_mm)
        try:
            onnx.checker.check_model(model)
        except Exception as e:
            raise QuantizeError("%s: internal error: the quantised model fails onnx.checker: %s" % (args.input, e))
        tmp = args.output + ".tmp"
        onnx.save(model, tmp)
        os.replace(tmp, args.output)
        log("%s: wrote %s (%.1f MB -> %.1f MB)" % (prog, args.output, os.path.getsize(args.input) / 1e6,
                                                   os.path.getsize(args.output) / 1e6))
    except QuantizeError as e:
        print("%s: error: %s" % (prog, e), file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
