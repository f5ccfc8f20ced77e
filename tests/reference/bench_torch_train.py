#!/usr/bin/python3
"""PyTorch speed reference for `transgesture-bench train`: the same network, loss and Adam
(float32, torch.set_num_threads(2)), training frames/s (and per CPU-second) per feedback mode, printed as
{"bench": "train", "feedback": MODE, "frames_per_s": N, "frames_per_cpu_s": C} lines. Not a test; run by hand:
  /usr/bin/python3 tests/reference/bench_torch_train.py [--steps 3] [--threads 2]
"""
import argparse
import json
import time

import torch
from torch import nn


class Net(nn.Module):
    def __init__(self, inp, h, layers):
        super().__init__()
        self.fc_in = nn.Linear(inp, h)
        self.ln_in = nn.LayerNorm(h)
        self.gru = nn.GRU(h, h, layers, batch_first=True)
        self.ln_gru = nn.LayerNorm(h)
        self.fc_out = nn.Linear(h, h)
        self.ln_out = nn.LayerNorm(h)

    def forward(self, x, state=None):
        g, state = self.gru(self.ln_in(self.fc_in(x)), state)
        return self.ln_out(self.fc_out(self.ln_gru(g))), state


class TransGesture(nn.Module):
    def __init__(self, inp, d, h, layers):
        super().__init__()
        self.d = d
        self.enc, self.pre, self.joint = Net(inp, h, layers), Net(d, h, layers), nn.Linear(h, d)

    def forward(self, x, y, mode, p):
        b, t = x.shape[0], x.shape[1]
        e, _ = self.enc(x)
        if mode == "teacher":  # the prediction network runs over the whole sequence at once
            prev = torch.cat([torch.zeros(b, 1, self.d), y[:, :-1]], 1)
            q, _ = self.pre(prev)
            return torch.tanh(self.joint(e + q))
        state, prev, outs = None, torch.zeros(b, self.d), []
        for i in range(t):
            if mode == "scheduled" and i > 0:
                m = (torch.rand(b, 1) < p).float()
                prev = m * y[:, i - 1] + (1 - m) * prev
            q, state = self.pre(prev.unsqueeze(1), state)
            prev = torch.tanh(self.joint(e[:, i] + q[:, 0]))
            outs.append(prev)
        return torch.stack(outs, 1)


def loss_fn(pred, y):
    mse = ((pred - y) ** 2).mean()
    vel = ((pred.diff(dim=1) - y.diff(dim=1)) ** 2).mean()
    mean = ((pred.mean(1) - y.mean(1)) ** 2).mean()
    var = ((pred.var(1) - y.var(1)) ** 2).mean()
    return mse + vel + 2 * mean + 5 * var


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--chunk", type=int, default=256)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--output-dim", type=int, default=54)
    ap.add_argument("--feedback", nargs="*", default=["model", "teacher", "scheduled"])
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    model = TransGesture(13, a.output_dim, a.hidden, 2)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    x = torch.randn(a.batch, a.chunk, 13)
    y = 0.5 * torch.tanh(torch.randn(a.batch, a.chunk, a.output_dim))
    for mode in a.feedback:
        def step():
            opt.zero_grad()
            loss_fn(model(x, y, mode, 0.5), y).backward()
            opt.step()
        step()  # warm-up
        t0, c0 = time.perf_counter(), time.process_time()  # process_time: CPU of all threads
        for _ in range(a.steps):
            step()
        frames = a.batch * a.chunk * a.steps
        fps, cps = frames / (time.perf_counter() - t0), frames / (time.process_time() - c0)
        print(json.dumps({"bench": "train", "feedback": mode, "frames_per_s": round(fps, 1),
                          "frames_per_cpu_s": round(cps, 1)}), flush=True)


if __name__ == "__main__":
    main()
