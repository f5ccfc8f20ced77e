#!/usr/bin/python3
"""Golden files for tests/test_model_parity.cpp: the TransGesture network built from stock
PyTorch modules (torch 1.13, float64), tiny sizes, fixed weights. Writes into tests/fixtures/model/:
  names.txt            one line per parameter: name and shape (state_dict order)
  params.npy           all parameters flattened in that order
  x.npy [B*T, IN], y.npy [B*T, D]      inputs (already standardised) and targets, batch-major
  sched_mask.npy [T, B]                1 = ground truth fed at step t (scheduled feedback)
  {model,teacher,sched}_pred.npy [B*T, D], _loss.npy [total, mse, vel, mean, var], _grad.npy
  adam2.npy            parameters after two Adam steps (lr 1e-3) on the model-feedback loss
Run: /usr/bin/python3 tests/reference/make_model_golden.py
"""
import os

import numpy as np
import torch
from torch import nn

torch.set_default_dtype(torch.float64)
IN, H, D, L, B, T = 13, 8, 6, 2, 3, 7
LAMBDA_VEL, LAMBDA_MEAN, LAMBDA_VAR = 1.0, 2.0, 5.0
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "model")


class Net(nn.Module):
    def __init__(self, inp):
        super().__init__()
        self.fc_in = nn.Linear(inp, H)
        self.ln_in = nn.LayerNorm(H)
        self.gru = nn.GRU(H, H, L, batch_first=True)
        self.ln_gru = nn.LayerNorm(H)
        self.fc_out = nn.Linear(H, H)
        self.ln_out = nn.LayerNorm(H)

    def forward(self, x, h=None):  # x [B, T, inp]
        g, h = self.gru(self.ln_in(self.fc_in(x)), h)
        return self.ln_out(self.fc_out(self.ln_gru(g))), h


class TransGesture(nn.Module):
    def __init__(self):
        super().__init__()
        self.enc = Net(IN)
        self.pre = Net(D)
        self.joint = nn.Linear(H, D)

    def forward(self, x, y, mask):  # mask [T, B]: 1 feeds ground truth
        e, _ = self.enc(x)
        h, prev, outs = None, torch.zeros(x.shape[0], D), []
        for t in range(x.shape[1]):
            if t == 0:
                inp = torch.zeros(x.shape[0], D)
            else:
                m = mask[t].unsqueeze(1)
                inp = m * y[:, t - 1] + (1 - m) * prev
            p, h = self.pre(inp.unsqueeze(1), h)
            prev = torch.tanh(self.joint(e[:, t] + p[:, 0]))
            outs.append(prev)
        return torch.stack(outs, 1)


def losses(pred, y):
    mse = ((pred - y) ** 2).mean()
    vel = ((pred.diff(dim=1) - y.diff(dim=1)) ** 2).mean()
    mean = ((pred.mean(1) - y.mean(1)) ** 2).mean()
    var = ((pred.var(1, unbiased=True) - y.var(1, unbiased=True)) ** 2).mean()
    total = mse + LAMBDA_VEL * vel + LAMBDA_MEAN * mean + LAMBDA_VAR * var
    return total, torch.stack([total, mse, vel, mean, var])


def flat(tensors):
    return np.concatenate([t.detach().numpy().ravel() for t in tensors])


def save(name, a):
    np.save(os.path.join(OUT, name), np.ascontiguousarray(a, dtype=np.float64))


def main():
    os.makedirs(OUT, exist_ok=True)
    torch.manual_seed(5)
    model = TransGesture()
    with torch.no_grad():  # LayerNorm away from 1/0 so its parameters are really tested
        for name, p in model.named_parameters():
            if ".ln_" in name:
                p.add_(0.2 * torch.randn_like(p))
    x = torch.randn(B, T, IN)
    y = 0.6 * torch.tanh(torch.randn(B, T, D).cumsum(1) * 0.5)
    sched = (torch.rand(T, B) < 0.5).double()
    with open(os.path.join(OUT, "names.txt"), "w") as f:
        for name, p in model.named_parameters():
            f.write(name + " " + " ".join(str(s) for s in p.shape) + "\n")
    save("params.npy", flat(model.parameters()))
    save("x.npy", x.reshape(B * T, IN).numpy())
    save("y.npy", y.reshape(B * T, D).numpy())
    save("sched_mask.npy", sched.numpy())
    masks = {"model": torch.zeros(T, B), "teacher": torch.ones(T, B), "sched": sched}
    for tag, mask in masks.items():
        model.zero_grad()
        pred = model(x, y, mask)
        total, terms = losses(pred, y)
        total.backward()
        save(tag + "_pred.npy", pred.detach().reshape(B * T, D).numpy())
        save(tag + "_loss.npy", terms.detach().numpy())
        save(tag + "_grad.npy", flat(p.grad for p in model.parameters()))
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    for _ in range(2):
        opt.zero_grad()
        losses(model(x, y, masks["model"]), y)[0].backward()
        opt.step()
    save("adam2.npy", flat(model.parameters()))


if __name__ == "__main__":
    main()
