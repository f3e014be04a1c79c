#!/usr/bin/env python3
"""Peer for benches/train.rs: the same training step in PyTorch on the CPU.

Mirrors src/train/ and src/depth/: the cylindrical DispNet (wrap padding by concatenating the
opposite edge's columns, vertical zero padding; wrap-aware 3x3 stride-2 transposed convolutions;
wrap-aware bilinear 2x upsampling), PoseExpNet without masks, the cylindrical inverse warp with
a horizontally wrapping bilinear sampler, L1 photometric + second-order smoothness (0.2) over 4
scales, and one Adam step (lr 2e-4, beta1 0.9). Input: batch x 3 x H x W target and two sources.

Needs torch (`pip install torch numpy` in a virtualenv kept out of git). Prints one JSON line:
{"median_ms", "min_ms", "peak_mib", "runs", "params"}.
"""
import argparse
import json
import math
import resource
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

ENC = [32, 64, 128, 256, 512, 512, 512]
ENC_K = [7, 5, 3, 3, 3, 3, 3]
DEC = [512, 512, 256, 128, 64, 32, 16]
FIRST_HEAD = 3
POSE = [16, 32, 64, 128, 256, 256, 256]


def wrap_pad(x, left, right):
    parts = []
    if left:
        parts.append(x[..., -left:])
    parts.append(x)
    if right:
        parts.append(x[..., :right])
    return torch.cat(parts, 3) if len(parts) > 1 else x


class WrapConv(nn.Module):
    def __init__(self, cin, cout, k, stride=1):
        super().__init__()
        self.p = (k - 1) // 2
        self.s = stride
        self.conv = nn.Conv2d(cin, cout, k, stride, padding=(self.p, 0))

    def forward(self, x):
        left, right = (self.p, self.p) if self.s == 1 else (self.p, max(self.p - 1, 0))
        return self.conv(wrap_pad(x, left, right))


class WrapUp(nn.Module):
    def __init__(self, cin, cout):
        super().__init__()
        self.conv = nn.ConvTranspose2d(cin, cout, 3, 2, padding=(1, 1), output_padding=(1, 1))

    def forward(self, x):
        w = x.shape[3]
        y = F.conv_transpose2d(wrap_pad(x, 0, 1), self.conv.weight, self.conv.bias, 2, (1, 1), (1, 0))
        return y[..., : 2 * w]


def up2(x):
    h, w = x.shape[2:]
    y = F.interpolate(wrap_pad(x, 1, 1), size=(2 * h, 2 * (w + 2)), mode="bilinear", align_corners=False)
    return y[..., 2 : 2 + 2 * w]


class DispNet(nn.Module):
    def __init__(self, width):
        super().__init__()
        sc = lambda c: max(1, round(c * width))
        enc = [sc(c) for c in ENC]
        dec = [sc(c) for c in DEC]
        self.down, self.conv = nn.ModuleList(), nn.ModuleList()
        cin = 3
        for c, k in zip(enc, ENC_K):
            self.down.append(WrapConv(cin, c, k, 2))
            self.conv.append(WrapConv(c, c, k))
            cin = c
        self.up, self.iconv = nn.ModuleList(), nn.ModuleList()
        cin = enc[6]
        for d in range(7):
            skip = enc[5 - d] if d < 6 else 0
            disp = 1 if d > FIRST_HEAD else 0
            self.up.append(WrapUp(cin, dec[d]))
            self.iconv.append(WrapConv(dec[d] + skip + disp, dec[d], 3))
            cin = dec[d]
        self.heads = nn.ModuleList([WrapConv(c, 1, 3) for c in dec[FIRST_HEAD:]])

    def forward(self, x):
        h = x.shape[2]
        x = x * 2 - 1
        skips = []
        for down, conv in zip(self.down, self.conv):
            x = F.relu(conv(F.relu(down(x))))
            skips.append(x)
        disps = []
        for d in range(7):
            rows = skips[5 - d].shape[2] if d < 6 else h
            parts = [F.relu(self.up[d](x))[:, :, :rows]]
            if d < 6:
                parts.append(skips[5 - d])
            if disps:
                parts.append(up2(disps[-1])[:, :, :rows])
            x = F.relu(self.iconv[d](torch.cat(parts, 1)))
            if d >= FIRST_HEAD:
                disps.append(torch.sigmoid(self.heads[d - FIRST_HEAD](x)) * 10 + 0.01)
        return disps[::-1]


class PoseNet(nn.Module):
    def __init__(self, n=2):
        super().__init__()
        self.n = n
        cin = 3 * (1 + n)
        self.convs = nn.ModuleList()
        for c, k in zip(POSE, ENC_K):
            self.convs.append(WrapConv(cin, c, k, 2))
            cin = c
        self.pose = nn.Conv2d(256, 6 * n, 1)

    def forward(self, tgt, srcs):
        x = torch.cat([tgt] + srcs, 1) * 2 - 1
        for c in self.convs:
            x = F.relu(c(x))
        return self.pose(x).mean((2, 3)).view(-1, self.n, 6) * 0.01


def rays(w, h, hmax):
    x = torch.arange(w, dtype=torch.float32)
    y = torch.arange(h, dtype=torch.float32)
    th = 2 * math.pi * (x + 0.5) / w - math.pi
    hh = hmax * (2 * (y + 0.5) / h - 1)
    th, hh = th.view(1, w).expand(h, w), hh.view(h, 1).expand(h, w)
    return torch.stack([th.sin(), hh, th.cos()]).view(1, 3, h * w)


def euler(v):
    t = v[:, :3].unsqueeze(2)
    rx, ry, rz = v[:, 3], v[:, 4], v[:, 5]
    cx, sx, cy, sy, cz, sz = rx.cos(), rx.sin(), ry.cos(), ry.sin(), rz.cos(), rz.sin()
    r = torch.stack([
        cy * cz, -cy * sz, sy,
        sx * sy * cz + cx * sz, -sx * sy * sz + cx * cz, -sx * cy,
        -cx * sy * cz + sx * sz, cx * sy * sz + sx * cz, cx * cy], 1).view(-1, 3, 3)
    return r, t


def sample_wrap(src, x, y):
    b, c, hs, ws = src.shape
    valid = ((y >= -0.5) & (y < hs - 0.5)).float()
    x0 = x.floor()
    fx = (x - x0).unsqueeze(1)
    ix0 = x0.long().remainder(ws)
    ix1 = (ix0 + 1).remainder(ws)
    yc = y.clamp(0, hs - 1)
    y0 = yc.floor().clamp(0, hs - 2)
    fy = (yc - y0).unsqueeze(1)
    iy0 = y0.long() * ws
    iy1 = iy0 + ws
    flat = src.reshape(b, c, hs * ws)
    g = lambda i: flat.gather(2, i.unsqueeze(1).expand(b, c, i.shape[1]))
    top = g(iy0 + ix0) * (1 - fx) + g(iy0 + ix1) * fx
    bot = g(iy1 + ix0) * (1 - fx) + g(iy1 + ix1) * fx
    return top * (1 - fy) + bot * fy, valid


def warp(src, depth, pose, ray, hmax):
    b, _, h, w = depth.shape
    p = depth.view(b, 1, h * w) * ray
    r, t = euler(pose)
    q = r.bmm(p) + t
    d = (q[:, 0] ** 2 + q[:, 2] ** 2).clamp_min(1e-12).sqrt()
    th = torch.atan2(q[:, 0], q[:, 2])
    x = (th + math.pi) * w / (2 * math.pi) - 0.5
    y = (q[:, 1] / d / hmax + 1) * h / 2 - 0.5
    img, valid = sample_wrap(src, x, y)
    valid = valid * (d > 1e-3).float()
    return img.view(b, -1, h, w), valid.view(b, 1, h, w)


def smooth2(d):
    dx = lambda t: t.roll(-1, 3) - t
    dy = lambda t: torch.cat([t[:, :, 1:], t[:, :, -1:]], 2) - t
    gx, gy = dx(d), dy(d)
    return dx(gx).abs().mean() + dy(gx).abs().mean() + dx(gy).abs().mean() + dy(gy).abs().mean()


def loss_fn(disps, poses, tgt, srcs, hmax, rays_by_scale):
    total = 0
    for s, disp in enumerate(disps):
        if s:
            tgt = F.avg_pool2d(tgt, 2, ceil_mode=True, count_include_pad=False)
            srcs = [F.avg_pool2d(x, 2, ceil_mode=True, count_include_pad=False) for x in srcs]
        depth = 1 / disp
        photo = 0
        for i, src in enumerate(srcs):
            img, valid = warp(src, depth, poses[:, i], rays_by_scale[s], hmax)
            e = (img - tgt).abs().mean(1, keepdim=True)
            photo = photo + (e * valid).sum() / valid.sum().clamp_min(1)
        total = total + photo / len(srcs) + 0.2 * smooth2(disp) / 2 ** s
    return total / len(disps)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--width", type=float, default=1.0)
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--size", default="512x128")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    if a.threads:
        torch.set_num_threads(a.threads)
    w, h = map(int, a.size.split("x"))
    torch.manual_seed(0)
    depth, pose = DispNet(a.width), PoseNet()
    params = list(depth.parameters()) + list(pose.parameters())
    opt = torch.optim.Adam(params, lr=2e-4, betas=(0.9, 0.999))
    gen = torch.Generator().manual_seed(1)
    tgt = torch.rand(a.batch, 3, h, w, generator=gen)
    srcs = [torch.rand(a.batch, 3, h, w, generator=gen) for _ in range(2)]
    hmax = math.pi * h / w
    rays_by_scale = [rays(w >> s, -(-h // (1 << s)), hmax) for s in range(4)]
    times = []
    for i in range(a.runs + 1):
        t0 = time.perf_counter()
        opt.zero_grad()
        loss = loss_fn(depth(tgt), pose(tgt, srcs), tgt, srcs, hmax, rays_by_scale)
        loss.backward()
        opt.step()
        if i:
            times.append((time.perf_counter() - t0) * 1e3)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps({"median_ms": statistics.median(times), "min_ms": min(times), "peak_mib": peak,
                      "runs": a.runs, "params": sum(p.numel() for p in params)}))


if __name__ == "__main__":
    main()
