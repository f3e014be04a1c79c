#!/usr/bin/env python3
"""Peer for benches/depth.rs: the same cylindrical DispNet, built op for op as an ONNX graph
from a cylstereo weight file and run with onnxruntime on the CPU.

Every layer mirrors src/depth/: wrap padding by concatenating the opposite edge's columns, then
Conv with vertical padding only; wrap-aware ConvTranspose (one wrapped column appended, the
extra output column dropped); wrap-aware bilinear 2x upsampling (Resize, half-pixel, on a
1-column wrap-padded input, cropped). The bench checks that both outputs agree.

Needs onnxruntime, onnx and numpy (`pip install onnxruntime onnx numpy` in a virtualenv kept
out of git). Prints one JSON line: {"median_ms", "min_ms", "cpu_ms", "peak_mib", "runs"}
(cpu_ms: CPU time of all threads per run).
"""
import argparse
import json
import struct
import sys
import time

import numpy as np
import onnx
import onnxruntime as ort
from onnx import TensorProto, helper, numpy_helper

ENCODER_KERNELS = [7, 5, 3, 3, 3, 3, 3]
FIRST_HEAD_STAGE = 3


def read_safetensors(path):
    """Tensors (float32 numpy) and metadata of a safetensors file."""
    with open(path, "rb") as f:
        data = f.read()
    n = struct.unpack("<Q", data[:8])[0]
    header = json.loads(data[8 : 8 + n])
    meta = header.pop("__metadata__", {})
    base = 8 + n
    tensors = {}
    for name, t in header.items():
        assert t["dtype"] == "F32", name
        a, b = t["data_offsets"]
        tensors[name] = np.frombuffer(data[base + a : base + b], dtype=np.float32).reshape(t["shape"])
    return tensors, meta


class Graph:
    def __init__(self, weights, wrap):
        self.w = weights
        self.wrap = wrap
        self.nodes = []
        self.inits = []
        self.count = 0

    def name(self, base):
        self.count += 1
        return f"{base}_{self.count}"

    def const(self, values, dtype=np.int64):
        n = self.name("c")
        self.inits.append(numpy_helper.from_array(np.array(values, dtype=dtype), n))
        return n

    def node(self, op, inputs, **attrs):
        out = self.name(op.lower())
        self.nodes.append(helper.make_node(op, inputs, [out], **attrs))
        return out

    def param(self, key):
        if key not in self.w:
            return None
        n = key
        if not any(i.name == n for i in self.inits):
            self.inits.append(numpy_helper.from_array(self.w[key], n))
        return n

    def slice(self, x, axis, start, end):
        return self.node("Slice", [x, self.const([start]), self.const([end]), self.const([axis])])

    def wrap_pad(self, x, width, left, right):
        parts = []
        if left:
            parts.append(self.slice(x, 3, width - left, width))
        parts.append(x)
        if right:
            parts.append(self.slice(x, 3, 0, right))
        return self.node("Concat", parts, axis=3) if len(parts) > 1 else x

    def conv(self, x, width, prefix, stride):
        weight = self.param(prefix + ".weight")
        k = self.w[prefix + ".weight"].shape[2]
        p = (k - 1) // 2
        if self.wrap:
            right = p if stride == 1 else max(p - 1, 0)
            x = self.wrap_pad(x, width, p, right)
            pads = [p, 0, p, 0]
        else:
            pads = [p, p, p, p]
        inputs = [x, weight] + ([self.param(prefix + ".bias")] if prefix + ".bias" in self.w else [])
        return self.node("Conv", inputs, kernel_shape=[k, k], strides=[stride, stride], pads=pads)

    def upconv(self, x, width, prefix):
        inputs = [self.param(prefix + ".weight"), self.param(prefix + ".bias")]
        if self.wrap:
            x = self.wrap_pad(x, width, 0, 1)
            y = self.node("ConvTranspose", [x] + inputs, kernel_shape=[3, 3], strides=[2, 2],
                          pads=[1, 1, 1, 1], output_padding=[1, 0])
            return self.slice(y, 3, 0, 2 * width)
        return self.node("ConvTranspose", [x] + inputs, kernel_shape=[3, 3], strides=[2, 2],
                         pads=[1, 1, 1, 1], output_padding=[1, 1])

    def upsample(self, x, height, width):
        if self.wrap:
            xp = self.wrap_pad(x, width, 1, 1)
            sizes = self.const([1, 1, 2 * height, 2 * (width + 2)])
            y = self.node("Resize", [xp, "", "", sizes], mode="linear",
                          coordinate_transformation_mode="half_pixel")
            return self.slice(y, 3, 2, 2 * width + 2)
        sizes = self.const([1, 1, 2 * height, 2 * width])
        return self.node("Resize", [x, "", "", sizes], mode="linear",
                         coordinate_transformation_mode="half_pixel")


def build(weights, wrap, height, width):
    g = Graph(weights, wrap)
    x = g.node("Sub", [g.node("Mul", ["image", g.const([2.0], np.float32)]), g.const([1.0], np.float32)])
    sizes = []  # (rows, cols) of each encoder output
    skips = []
    h, w = height, width
    for i in range(7):
        x = g.node("Relu", [g.conv(x, w, f"encoder.{i}.down.conv", 2)])
        h, w = (h + 1) // 2, w // 2
        x = g.node("Relu", [g.conv(x, w, f"encoder.{i}.conv.conv", 1)])
        skips.append(x)
        sizes.append((h, w))
    disps = []
    for d in range(7):
        rows, cols = sizes[5 - d] if d < 6 else (height, width)
        up = g.node("Relu", [g.upconv(x, w, f"decoder.{d}.up.conv")])
        if 2 * h != rows:
            up = g.slice(up, 2, 0, rows)
        parts = [up]
        if d < 6:
            parts.append(skips[5 - d])
        if disps:
            dh, dw, dn = disps[-1]
            u = g.upsample(dn, dh, dw)
            if 2 * dh != rows:
                u = g.slice(u, 2, 0, rows)
            parts.append(u)
        x = g.node("Relu", [g.conv(g.node("Concat", parts, axis=1), cols, f"decoder.{d}.iconv.conv", 1)])
        h, w = rows, cols
        if d >= FIRST_HEAD_STAGE:
            logits = g.conv(x, w, f"heads.{d - FIRST_HEAD_STAGE}.conv", 1)
            disp = g.node("Add", [g.node("Mul", [g.node("Sigmoid", [logits]), g.const([10.0], np.float32)]),
                                  g.const([0.01], np.float32)])
            disps.append((h, w, disp))
    outputs = [disps[3][2], disps[2][2], disps[1][2], disps[0][2]]  # finest first
    graph = helper.make_graph(
        g.nodes, "cyl_dispnet",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, height, width])],
        [helper.make_tensor_value_info(o, TensorProto.FLOAT, None) for o in outputs],
        g.inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    return model


def vm_kib(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0


def reset_peak():
    """Resets VmHWM to the current RSS (Linux: write 5 to clear_refs)."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--weights", required=True)
    ap.add_argument("--height", type=int, required=True)
    ap.add_argument("--width", type=int, required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--input", help="raw f32 [1,3,H,W] input; random if omitted")
    ap.add_argument("--output", help="write the finest disparity here (raw f32)")
    args = ap.parse_args()

    weights, meta = read_safetensors(args.weights)
    wrap = meta.get("cylstereo.wrap", "true") == "true"
    model = build(weights, wrap, args.height, args.width)
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = args.threads
    opts.inter_op_num_threads = 1
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    # No busy-waiting between ops: spinning threads would count as CPU time (and steal cores
    # from everything else on a shared machine); rayon on the burn side parks its threads too.
    opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
    sess = ort.InferenceSession(model.SerializeToString(), opts, providers=["CPUExecutionProvider"])
    shape = (1, 3, args.height, args.width)
    if args.input:
        image = np.fromfile(args.input, dtype=np.float32).reshape(shape)
    else:
        image = np.random.default_rng(0).random(shape, dtype=np.float32)
    feed = {"image": image}
    # Peak memory: high-water mark over the warm-up and timed runs above the resident size
    # once the weights are loaded (activations, arenas and workspaces, not the weights).
    reset_peak()
    base = vm_kib("VmRSS")
    out = sess.run(None, feed)  # warm-up (also allocates the arena)
    times = []
    cpu = time.process_time()
    for _ in range(args.runs):
        t = time.perf_counter()
        out = sess.run(None, feed)
        times.append((time.perf_counter() - t) * 1e3)
    cpu_ms = (time.process_time() - cpu) * 1e3 / args.runs
    peak = vm_kib("VmHWM")
    if args.output:
        out[0].astype(np.float32).tofile(args.output)
    times.sort()
    print(json.dumps({
        "median_ms": times[len(times) // 2],
        "min_ms": times[0],
        "cpu_ms": cpu_ms,
        "peak_mib": max(peak - base, 0) / 1024.0,
        "runs": args.runs,
        "onnxruntime": ort.__version__,
    }))


if __name__ == "__main__":
    sys.exit(main())
