#!/usr/bin/python3
"""Exports the ALIKE keypoint/descriptor network with its published weights to ONNX (plugin "alike").

ALIKE (Zhao et al., IEEE TMM 2022; BSD-3 weights in ../shared/data/feature_weights_aliked_alike/alike/,
see SOURCE.md there) is re-implemented here from its published architecture (ALNet):
  block1 = ConvBlock(3 -> c1): two 3x3 conv + BatchNorm + ReLU at full resolution
  maxpool 2 -> block2 = ResBlock(c1 -> c2)   (H/2)     ResBlock: torchvision BasicBlock with a 1x1
  maxpool 4 -> block3 = ResBlock(c2 -> c3)   (H/8)     conv (with bias) as the shortcut
  maxpool 4 -> block4 = ResBlock(c3 -> c4)   (H/32)
  conv1..conv4: 1x1 (no bias) to dim/4 each + ReLU, bilinear upsampling (align_corners) x2/x8/x32,
  concatenation (dim channels), [alike-l: convhead1 1x1 + ReLU], convhead2 1x1 dim -> dim + 1:
  the first dim channels are the dense descriptor map, the last one the score logit (sigmoid).

The ONNX model ("alike-<k>.onnx"):
  input  image           [1,1,H,W] float32, GRAYSCALE in [0,1]. ALIKE was trained on RGB; a gray image
                         is what its RGB input sees when the three channels are equal, so the three
                         input-channel slices of block1.conv1 are summed into one (exact).
                         H and W are dynamic but must be multiples of 32 (the plugin pads with zeros at
                         the bottom/right, as ALIKE's extract_dense_map does, and crops the outputs).
  outputs score_map      [1,1,H,W] float32 in (0,1)
          descriptor_map [1,dim,H,W] float32, unit L2 norm over the channels at every pixel
The key-point detection (ALIKE's DKD: max-pool NMS, border removal, top-k / threshold, soft-argmax
sub-pixel refinement) and the descriptor sampling run in C++ (plugins/alike).

Every state_dict key must be consumed by the network (and every network parameter/buffer come from the
state_dict); otherwise the export fails naming the keys.

Golden ("alike-<k>_golden.json"): the PyTorch model and a PyTorch DKD (same definitions as ALIKE's
soft_detect.py) run on a fixed crop of a KITTI frame; the C++ test compares the ONNX Runtime output.

--benchmark-models also writes FULL-SIZE, RANDOM-WEIGHT SuperPoint (raw heads, the published VGG-style
encoder 64-64-128-128, heads 256->65 and 256->256) and LightGlue (9 layers, 256-dim, 4 heads, self +
cross attention, rotary keypoint encoding; decoupled interface) models, for timing only.

  /usr/bin/python3 scripts/export_alike.py --out BUILD/alike_models [--models t,s,n,l] [--benchmark-models]
Needs Debian python3-torch (1.13) and python3-pil.
"""

import argparse
import json
import os
import sys

try:
    import torch
    import torch.nn as nn
    import torch.nn.functional as F
except ImportError:  # pragma: no cover
    sys.exit("export_alike: PyTorch is missing (Debian: apt-get install python3-torch)")

OPSET = 17

# ALIKE's published configurations (c1, c2, c3, c4, dim, single_head).
CONFIGS = {
    't': (8, 16, 32, 64, 64, True),
    's': (8, 16, 48, 96, 96, True),
    'n': (16, 32, 64, 128, 128, True),
    'l': (32, 64, 128, 128, 128, False),
}

# Golden: crop of KITTI 00 frame 000000 (neither side a multiple of 32, so padding is exercised).
GOLDEN_IMAGE = 'kitti_odometry_00_first_frames/image_0/000000.png'
GOLDEN_CROP = (300, 40, 600, 300)  # x, y, width, height
GOLDEN_RADIUS = 2
GOLDEN_TOP_K = 400
GOLDEN_SAMPLES = 64  # score / descriptor map samples at fixed pixels


class ConvBlock(nn.Module):
    def __init__(self, cin, cout):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)

    def forward(self, x):
        x = F.relu(self.bn1(self.conv1(x)))
        return F.relu(self.bn2(self.conv2(x)))


class ResBlock(nn.Module):
    def __init__(self, cin, cout):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.downsample = nn.Conv2d(cin, cout, 1)

    def forward(self, x):
        out = F.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return F.relu(out + self.downsample(x))


class Alike(nn.Module):
    """ALNet; forward(image [B,1,H,W] gray in [0,1], H, W multiples of 32) -> score map, unit descriptor map."""

    def __init__(self, c1, c2, c3, c4, dim, single_head):
        super().__init__()
        self.block1 = ConvBlock(3, c1)
        self.block2 = ResBlock(c1, c2)
        self.block3 = ResBlock(c2, c3)
        self.block4 = ResBlock(c3, c4)
        self.conv1 = nn.Conv2d(c1, dim // 4, 1, bias=False)
        self.conv2 = nn.Conv2d(c2, dim // 4, 1, bias=False)
        self.conv3 = nn.Conv2d(c3, dim // 4, 1, bias=False)
        self.conv4 = nn.Conv2d(c4, dim // 4, 1, bias=False)
        self.single_head = single_head
        if not single_head:
            self.convhead1 = nn.Conv2d(dim, dim, 1, bias=False)
        self.convhead2 = nn.Conv2d(dim, dim + 1, 1, bias=False)
        self.dim = dim
        self.gray = False

    def to_gray(self):
        """Folds the RGB input of block1.conv1 into one gray channel (exact for R = G = B)."""
        w = self.block1.conv1.weight.data
        conv = nn.Conv2d(1, w.shape[0], 3, padding=1, bias=False)
        conv.weight.data = w.sum(dim=1, keepdim=True)
        self.block1.conv1 = conv
        self.gray = True

    def forward(self, image):
        x1 = self.block1(image)
        x2 = self.block2(F.max_pool2d(x1, 2, 2))
        x3 = self.block3(F.max_pool2d(x2, 4, 4))
        x4 = self.block4(F.max_pool2d(x3, 4, 4))
        x1 = F.relu(self.conv1(x1))
        x2 = F.relu(self.conv2(x2))
        x3 = F.relu(self.conv3(x3))
        x4 = F.relu(self.conv4(x4))
        up = lambda x, s: F.interpolate(x, scale_factor=s, mode='bilinear', align_corners=True)
        x = torch.cat([x1, up(x2, 2), up(x3, 8), up(x4, 32)], dim=1)
        if not self.single_head:
            x = F.relu(self.convhead1(x))
        x = self.convhead2(x)
        scores = torch.sigmoid(x[:, -1:, :, :])
        desc = F.normalize(x[:, :-1, :, :], p=2, dim=1)
        return scores, desc


def load_alike(kind, weights_dir):
    path = os.path.join(weights_dir, 'alike-%s.pth' % kind)
    if not os.path.exists(path):
        sys.exit('export_alike: no weights file %s' % path)
    state = torch.load(path, map_location='cpu')
    net = Alike(*CONFIGS[kind])
    own = net.state_dict()
    missing = sorted(set(own) - set(state))
    unused = sorted(set(state) - set(own))
    if missing or unused:
        sys.exit('export_alike: %s does not fit ALIKE-%s: missing %s, unused %s' % (path, kind, missing, unused))
    for k, v in state.items():
        if tuple(v.shape) != tuple(own[k].shape):
            sys.exit('export_alike: %s: %s has shape %s, the network %s' % (path, k, tuple(v.shape), tuple(own[k].shape)))
    net.load_state_dict(state, strict=True)
    net.eval()
    return net, path, len(state)


# ---- DKD (ALIKE's soft_detect.py), the reference for the C++ post-processing ---------------------

def max_pool(x, r):
    return F.max_pool2d(x, kernel_size=2 * r + 1, stride=1, padding=r)


def simple_nms(scores, r):
    zeros = torch.zeros_like(scores)
    max_mask = scores == max_pool(scores, r)
    for _ in range(2):
        supp_mask = max_pool(max_mask.float(), r) > 0
        supp_scores = torch.where(supp_mask, zeros, scores)
        new_max_mask = supp_scores == max_pool(supp_scores, r)
        max_mask = max_mask | (new_max_mask & (~supp_mask))
    return torch.where(max_mask, scores, zeros)


def bilinear(maps, xy):
    """maps [C,H,W], xy [N,2] pixels -> [N,C] (grid_sample, align_corners=True)."""
    c, h, w = maps.shape
    g = xy / xy.new_tensor([w - 1, h - 1]) * 2 - 1
    return F.grid_sample(maps[None], g.view(1, 1, -1, 2), mode='bilinear', align_corners=True)[0, :, 0, :].t()


def dkd(scores_map, desc_map, radius, top_k, temperature=0.1):
    """scores_map [1,1,H,W], desc_map [1,C,H,W] -> keypoints [N,2] (x, y px), scores [N], descriptors [N,C]."""
    _, _, h, w = scores_map.shape
    nms = simple_nms(scores_map, radius)
    nms[:, :, :radius + 1, :] = 0
    nms[:, :, :, :radius + 1] = 0
    nms[:, :, h - radius:, :] = 0
    nms[:, :, :, w - radius:] = 0
    idx = torch.topk(nms.view(-1), top_k).indices
    k = 2 * radius + 1
    patches = F.unfold(scores_map, kernel_size=k, padding=radius)[0].t()[idx]  # N x k*k
    lin = torch.linspace(-radius, radius, k)
    gy, gx = torch.meshgrid(lin, lin, indexing='ij')
    grid = torch.stack([gx.reshape(-1), gy.reshape(-1)], dim=1)  # k*k x 2, (dx, dy)
    e = ((patches - patches.max(dim=1).values[:, None]) / temperature).exp()
    residual = e @ grid / e.sum(dim=1)[:, None]
    xy = torch.stack([idx % w, idx // w], dim=1).float() + residual
    scores = bilinear(scores_map[0], xy)[:, 0]
    desc = F.normalize(bilinear(desc_map[0], xy), p=2, dim=1)
    return xy, scores, desc


def pad32(image):
    _, _, h, w = image.shape
    ph, pw = (-h) % 32, (-w) % 32
    return F.pad(image, (0, pw, 0, ph)), h, w


def export_alike(kind, args):
    net, wpath, nkeys = load_alike(kind, args.weights)
    # The gray model must equal the RGB model on a replicated gray image.
    probe = torch.rand(1, 1, 64, 96, generator=torch.Generator().manual_seed(7))
    with torch.no_grad():
        s_rgb, d_rgb = net(probe.expand(1, 3, 64, 96))
        net.to_gray()
        s_g, d_g = net(probe)
    fold_err = max((s_rgb - s_g).abs().max().item(), (d_rgb - d_g).abs().max().item())
    if fold_err > 1e-5:
        sys.exit('export_alike: gray folding changed the output by %g' % fold_err)
    onnx_path = os.path.join(args.out, 'alike-%s.onnx' % kind)
    torch.onnx.export(net, torch.zeros(1, 1, 96, 128), onnx_path, opset_version=OPSET,
                      input_names=['image'], output_names=['score_map', 'descriptor_map'],
                      dynamic_axes={'image': {2: 'H', 3: 'W'}, 'score_map': {2: 'H', 3: 'W'},
                                    'descriptor_map': {2: 'H', 3: 'W'}})
    entry = {'file': os.path.basename(onnx_path), 'weights': wpath, 'state_dict_keys': nkeys,
             'descriptor_dim': net.dim, 'input': 'image [1,1,H,W] gray in [0,1], H, W multiples of 32',
             'outputs': ['score_map [1,1,H,W]', 'descriptor_map [1,%d,H,W]' % net.dim]}
    if args.golden:
        entry['golden'] = write_golden(net, kind, args)
    return entry


def write_golden(net, kind, args):
    from PIL import Image
    import numpy as np
    path = os.path.join(args.data, GOLDEN_IMAGE)
    img = np.asarray(Image.open(path).convert('L'), dtype=np.float32) / 255.0
    x0, y0, cw, ch = GOLDEN_CROP
    crop = torch.from_numpy(img[y0:y0 + ch, x0:x0 + cw].copy())[None, None]
    with torch.no_grad():
        padded, h, w = pad32(crop)
        s, d = net(padded)
        s, d = s[:, :, :h, :w], d[:, :, :h, :w]
        kp, sc, de = dkd(s.clone(), d, GOLDEN_RADIUS, GOLDEN_TOP_K)
    g = torch.Generator().manual_seed(3)
    sx = torch.randint(0, w, (GOLDEN_SAMPLES,), generator=g)
    sy = torch.randint(0, h, (GOLDEN_SAMPLES,), generator=g)
    golden = {
        'image': GOLDEN_IMAGE, 'crop': list(GOLDEN_CROP), 'radius': GOLDEN_RADIUS, 'top_k': GOLDEN_TOP_K,
        'sub_pixel': True,
        'keypoints': kp.reshape(-1).tolist(), 'scores': sc.tolist(), 'descriptors': de.reshape(-1).tolist(),
        'sample_x': sx.tolist(), 'sample_y': sy.tolist(),
        'sample_scores': s[0, 0, sy, sx].tolist(),
        'sample_descriptors': d[0, :, sy, sx].t().reshape(-1).tolist(),
    }
    name = 'alike-%s_golden.json' % kind
    with open(os.path.join(args.out, name), 'w') as f:
        json.dump(golden, f)
    return name


# ---- full-size random-weight benchmark models -------------------------------------------------------

class SuperPointNet(nn.Module):
    """The published SuperPoint encoder/heads (raw-head export: semi [1,65,H/8,W/8], desc [1,256,H/8,W/8])."""

    def __init__(self):
        super().__init__()
        c = [1, 64, 64, 128, 128]
        self.enc = nn.ModuleList()
        for i in range(4):
            self.enc.append(nn.Conv2d(c[i], c[i + 1], 3, padding=1))
            self.enc.append(nn.Conv2d(c[i + 1], c[i + 1], 3, padding=1))
        self.conv_pa = nn.Conv2d(128, 256, 3, padding=1)
        self.conv_pb = nn.Conv2d(256, 65, 1)
        self.conv_da = nn.Conv2d(128, 256, 3, padding=1)
        self.conv_db = nn.Conv2d(256, 256, 1)

    def forward(self, image):
        x = image
        for i in range(4):
            x = F.relu(self.enc[2 * i](x))
            x = F.relu(self.enc[2 * i + 1](x))
            if i < 3:
                x = F.max_pool2d(x, 2, 2)
        semi = self.conv_pb(F.relu(self.conv_pa(x)))
        desc = self.conv_db(F.relu(self.conv_da(x)))
        return semi, desc


def rotate_half(x):
    shape = x.shape
    x = x.reshape(shape[0], shape[1], shape[2], -1, 2)
    return torch.stack((-x[..., 1], x[..., 0]), dim=-1).reshape(shape)


class Attention(nn.Module):
    def __init__(self, dim, heads, cross):
        super().__init__()
        self.heads = heads
        self.cross = cross
        if cross:
            self.to_qk = nn.Linear(dim, dim)
            self.to_v = nn.Linear(dim, dim)
        else:
            self.wqkv = nn.Linear(dim, 3 * dim)
        self.out = nn.Linear(dim, dim)
        self.ffn = nn.Sequential(nn.Linear(2 * dim, 2 * dim), nn.LayerNorm(2 * dim), nn.GELU(),
                                 nn.Linear(2 * dim, dim))

    def split(self, t):
        b, n, _ = t.shape
        return t.reshape(b, n, self.heads, -1).transpose(1, 2)

    @staticmethod
    def attend(q, k, v):
        a = torch.softmax(q @ k.transpose(-1, -2) / q.shape[-1] ** 0.5, dim=-1)
        return a @ v

    def merge(self, t):
        b, h, n, d = t.shape
        return t.transpose(1, 2).reshape(b, n, h * d)

    def self_forward(self, x, enc):
        q, k, v = self.wqkv(x).chunk(3, dim=-1)
        q, k, v = self.split(q), self.split(k), self.split(v)
        cos, sin = enc
        q = q * cos + rotate_half(q) * sin
        k = k * cos + rotate_half(k) * sin
        m = self.out(self.merge(self.attend(q, k, v)))
        return x + self.ffn(torch.cat([x, m], dim=-1))

    def cross_forward(self, x0, x1):
        qk0, qk1 = self.split(self.to_qk(x0)), self.split(self.to_qk(x1))
        v0, v1 = self.split(self.to_v(x0)), self.split(self.to_v(x1))
        m0 = self.out(self.merge(self.attend(qk0, qk1, v1)))
        m1 = self.out(self.merge(self.attend(qk1, qk0, v0)))
        return x0 + self.ffn(torch.cat([x0, m0], -1)), x1 + self.ffn(torch.cat([x1, m1], -1))


class LightGlueNet(nn.Module):
    """LightGlue's architecture (no early stopping / pruning, as in the decoupled ONNX exports)."""

    def __init__(self, dim=256, heads=4, layers=9, threshold=0.1):
        super().__init__()
        self.posenc = nn.Linear(2, dim // heads // 2, bias=False)
        self.self_attn = nn.ModuleList([Attention(dim, heads, False) for _ in range(layers)])
        self.cross_attn = nn.ModuleList([Attention(dim, heads, True) for _ in range(layers)])
        self.final_proj = nn.Linear(dim, dim)
        self.matchability = nn.Linear(dim, 1)
        self.threshold = threshold

    def encode(self, kpts):
        p = self.posenc(kpts)  # B x N x d/2
        cos, sin = torch.cos(p), torch.sin(p)
        # Each frequency for both members of a rotated pair (repeat_interleave, written with a
        # stack so that the ONNX export keeps N dynamic).
        cos = torch.stack([cos, cos], dim=-1).flatten(start_dim=-2)[:, None]
        sin = torch.stack([sin, sin], dim=-1).flatten(start_dim=-2)[:, None]
        return cos, sin

    def forward(self, kpts0, kpts1, desc0, desc1):
        e0, e1 = self.encode(kpts0), self.encode(kpts1)
        x0, x1 = desc0, desc1
        for sa, ca in zip(self.self_attn, self.cross_attn):
            x0 = sa.self_forward(x0, e0)
            x1 = sa.self_forward(x1, e1)
            x0, x1 = ca.cross_forward(x0, x1)
        m0, m1 = self.final_proj(x0), self.final_proj(x1)
        d = m0.shape[-1]
        sim = (m0 / d ** 0.25) @ (m1 / d ** 0.25).transpose(-1, -2)
        z0, z1 = self.matchability(x0), self.matchability(x1)
        cert = F.logsigmoid(z0) + F.logsigmoid(z1).transpose(1, 2)
        scores = F.log_softmax(sim, 2) + F.log_softmax(sim, 1) + cert  # B x N x M
        max0, max1 = scores.max(2), scores.max(1)
        i0 = max0.indices[0]
        mutual = max1.indices[0][i0] == torch.arange(i0.shape[0])
        mscores = max0.values[0].exp()
        valid = mutual & (mscores > self.threshold)
        idx0 = torch.nonzero(valid)[:, 0]
        matches = torch.stack([idx0, i0[idx0]], dim=1)
        return matches, mscores[idx0]


def export_benchmark_models(out):
    torch.manual_seed(0)
    sp = SuperPointNet().eval()
    lg = LightGlueNet().eval()
    # Random weights with some structure, so that int8-vs-fp32 fidelity (quantize_onnx.py, the
    # benchmark's *Int8VsFp32 cases) is measured on non-degenerate outputs; the timings do not
    # depend on the values. SuperPoint: He init (PyTorch's default init shrinks the activations
    # layer by layer until the heads output little more than their biases). LightGlue: small
    # residual branches, final projection 16 * identity + random, matchability bias 5, so that a
    # permuted noisy copy of a descriptor set has matches (otherwise no score reaches 0.1).
    with torch.no_grad():
        for m in sp.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, nonlinearity='relu')
                nn.init.normal_(m.bias, 0.0, 0.01)
        for layer in list(lg.self_attn) + list(lg.cross_attn):
            layer.ffn[3].weight.mul_(0.02)
            layer.ffn[3].bias.mul_(0.02)
        lg.final_proj.weight.add_(torch.eye(lg.final_proj.weight.shape[0]) * 16.0)
        lg.matchability.bias.fill_(5.0)
    torch.onnx.export(sp, torch.zeros(1, 1, 304, 400), os.path.join(out, 'superpoint_fullsize_random.onnx'),
                      opset_version=OPSET, input_names=['image'], output_names=['semi', 'desc'],
                      dynamic_axes={'image': {2: 'H', 3: 'W'}, 'semi': {2: 'h', 3: 'w'}, 'desc': {2: 'h', 3: 'w'}})
    n = 64
    inputs = (torch.rand(1, n, 2) * 2 - 1, torch.rand(1, n, 2) * 2 - 1,
              F.normalize(torch.randn(1, n, 256), dim=-1), F.normalize(torch.randn(1, n, 256), dim=-1))
    torch.onnx.export(lg, inputs, os.path.join(out, 'lightglue_fullsize_random.onnx'), opset_version=OPSET,
                      input_names=['kpts0', 'kpts1', 'desc0', 'desc1'], output_names=['matches0', 'mscores0'],
                      dynamic_axes={'kpts0': {1: 'N'}, 'kpts1': {1: 'M'}, 'desc0': {1: 'N'}, 'desc1': {1: 'M'},
                                    'matches0': {0: 'K'}, 'mscores0': {0: 'K'}})
    return {'superpoint': 'superpoint_fullsize_random.onnx', 'lightglue': 'lightglue_fullsize_random.onnx',
            'note': 'full-size architectures with RANDOM weights: for timing only'}


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--out', required=True)
    ap.add_argument('--data', default=os.path.join(here, '..', '..', 'shared', 'data'))
    ap.add_argument('--weights', default=None, help='folder of alike-*.pth (default DATA/feature_weights_aliked_alike/alike)')
    ap.add_argument('--models', default='t', help='comma-separated ALIKE configs among t,s,n,l')
    ap.add_argument('--no-golden', dest='golden', action='store_false')
    ap.add_argument('--benchmark-models', action='store_true')
    args = ap.parse_args()
    if args.weights is None:
        args.weights = os.path.join(args.data, 'feature_weights_aliked_alike', 'alike')
    os.makedirs(args.out, exist_ok=True)
    torch.set_num_threads(2)
    manifest = {'torch': torch.__version__, 'alike': {}}
    for kind in args.models.split(','):
        if kind not in CONFIGS:
            sys.exit('export_alike: unknown ALIKE config %r (known: t, s, n, l)' % kind)
        manifest['alike'][kind] = export_alike(kind, args)
    if args.benchmark_models:
        manifest['benchmark'] = export_benchmark_models(args.out)
    with open(os.path.join(args.out, 'manifest.json'), 'w') as f:
        json.dump(manifest, f, indent=1)
    print('export_alike: wrote %s' % ', '.join(sorted(os.listdir(args.out))))


if __name__ == '__main__':
    main()
