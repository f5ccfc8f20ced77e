#!/usr/bin/env python3
"""PyTorch reference for `transgesture-bench stream`: the TransGesture network (as in
include/transgesture/model.hpp) stepped one frame at a time for one stream, under no_grad.
Run with Debian's /usr/bin/python3 (torch 1.13). Prints one JSON line per thread count:
{"bench": "torch_stream", "threads": n, "us_per_frame_median": x, "us_per_frame_p99": y}.
Network only (no MFCC, smoothing or BVH): compare with our "stream" figure, which includes
smoothing and Euler conversion (a few microseconds)."""
import argparse
import json
import time

import torch
from torch import nn


class Net(nn.Module):
    def __init__(self, d_in, h, layers):
        super().__init__()
        self.fc_in, self.ln_in = nn.Linear(d_in, h), nn.LayerNorm(h)
        self.gru = nn.GRU(h, h, layers, batch_first=True)
        self.ln_gru, self.fc_out, self.ln_out = nn.LayerNorm(h), nn.Linear(h, h), nn.LayerNorm(h)

    def forward(self, x, state):
        u = self.ln_in(self.fc_in(x))
        g, state = self.gru(u, state)
        return self.ln_out(self.fc_out(self.ln_gru(g))), state


class TransGesture(nn.Module):
    def __init__(self, d_in=13, d_out=54, h=256, layers=2):
        super().__init__()
        self.enc, self.pre = Net(d_in, h, layers), Net(d_out, h, layers)
        self.joint = nn.Linear(h, d_out)

    def step(self, x, y_prev, he, hp):
        e, he = self.enc(x, he)
        p, hp = self.pre(y_prev, hp)
        return torch.tanh(self.joint(e + p)), he, hp


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--threads", type=int, nargs="+", default=[2, 1])
    a = ap.parse_args()
    torch.manual_seed(0)
    m = TransGesture(h=a.hidden).eval()
    xs = torch.randn(a.frames + 50, 1, 1, 13)
    for n in a.threads:
        torch.set_num_threads(n)
        he = torch.zeros(2, 1, a.hidden)
        hp = torch.zeros(2, 1, a.hidden)
        y = torch.zeros(1, 1, 54)
        us = []
        with torch.no_grad():
            for t in range(a.frames + 50):
                t0 = time.perf_counter()
                y, he, hp = m.step(xs[t], y, he, hp)
                if t >= 50:
                    us.append(1e6 * (time.perf_counter() - t0))
        us.sort()
        print(json.dumps({"bench": "torch_stream", "threads": n, "hidden": a.hidden,
                          "us_per_frame_median": round(us[len(us) // 2], 2),
                          "us_per_frame_p99": round(us[int(0.99 * len(us))], 2)}), flush=True)


if __name__ == "__main__":
    main()
