#!/usr/bin/python3
"""Golden files for tests/nn/test_nn_conv.cpp and tests/fgd/test_embedding_net.cpp, from stock
PyTorch modules in float64 (torch 1.13). Writes into tests/fixtures/fgd/:
  Per layer, with loss = sum(r * y) for a fixed random r:
    conv_{x,w,b,r,y,dx,dw,db}.npy        Conv1d(3, 4, 3, stride=2, padding=1) on x [2, 3, 9]
    convt_{x,w,b,r,y,dx,dw,db}.npy       ConvTranspose1d(3, 2, 3, stride=2, padding=1) on x [2, 3, 5]
    bn_{x,g,b,r,y,dx,dg,db,rm,rv,yeval}.npy  BatchNorm1d(3) training form on x [4, 3, 5]; rm/rv =
                                         running stats after that step; yeval = inference form
                                         (with those stats) on the same x
    lrelu_{x,y}.npy                      LeakyReLU(0.2)
  The embedding net (the GENEA numerical evaluations' architecture, dim 6, 17 frames, batch 5):
    net_names.txt                        parameters then buffers, name and shape, state_dict order
    net_params.npy                       all parameters flattened in that order
    net_x.npy [5, 17, 6]                 input windows
    net_feat.npy, net_recon.npy          training-mode forward
    net_loss.npy [1]                     the GENEA loss (per-sample mean L1 + mean L1 of frame
                                         differences, summed over the batch)
    net_grad.npy                         its gradient, flattened like the parameters
    net_buffers.npy                      BN running means/vars after that forward (names order)
    net_feat_eval.npy                    inference-mode features after that forward
    net_adam.npy                         parameters after that step with Adam(5e-4, (0.5, 0.999))
Run: /usr/bin/python3 tests/reference/make_fgd_golden.py
"""
import os

import numpy as np
import torch
from torch import nn

torch.set_default_dtype(torch.float64)
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "fgd")


def save(name, t):
    a = t.detach().numpy() if torch.is_tensor(t) else np.asarray(t)
    np.save(os.path.join(OUT, name + ".npy"), np.ascontiguousarray(a, dtype=np.float64))


def layer_case(prefix, module, x):
    x = x.clone().requires_grad_(True)
    y = module(x)
    r = torch.randn_like(y)
    (r * y).sum().backward()
    save(prefix + "_x", x)
    save(prefix + "_r", r)
    save(prefix + "_y", y)
    save(prefix + "_dx", x.grad)
    return y


def layers():
    conv = nn.Conv1d(3, 4, 3, stride=2, padding=1)
    layer_case("conv", conv, torch.randn(2, 3, 9))
    for n, t in [("w", conv.weight), ("b", conv.bias), ("dw", conv.weight.grad), ("db", conv.bias.grad)]:
        save("conv_" + n, t)
    convt = nn.ConvTranspose1d(3, 2, 3, stride=2, padding=1)
    layer_case("convt", convt, torch.randn(2, 3, 5))
    for n, t in [("w", convt.weight), ("b", convt.bias), ("dw", convt.weight.grad), ("db", convt.bias.grad)]:
        save("convt_" + n, t)
    bn = nn.BatchNorm1d(3)
    with torch.no_grad():
        bn.weight.copy_(1 + 0.3 * torch.randn(3))
        bn.bias.copy_(0.3 * torch.randn(3))
    x = 2 * torch.randn(4, 3, 5) + 1
    layer_case("bn", bn, x)
    for n, t in [("g", bn.weight), ("b", bn.bias), ("dg", bn.weight.grad), ("db", bn.bias.grad),
                 ("rm", bn.running_mean), ("rv", bn.running_var)]:
        save("bn_" + n, t)
    bn.eval()
    save("bn_yeval", bn(x))
    x = torch.randn(20)
    save("lrelu_x", x)
    save("lrelu_y", nn.LeakyReLU(0.2)(x))


def conv_norm_relu(cin, cout, downsample):
    k, s = (4, 2) if downsample else (3, 1)
    return nn.Sequential(nn.Conv1d(cin, cout, k, stride=s), nn.BatchNorm1d(cout), nn.LeakyReLU(0.2))


class Encoder(nn.Module):
    def __init__(self, dim, frames):
        super().__init__()
        self.net = nn.Sequential(conv_norm_relu(dim, 32, False), conv_norm_relu(32, 64, False),
                                 conv_norm_relu(64, 64, True), nn.Conv1d(64, 32, 3))
        length = ((frames - 8) // 2 + 1) - 2
        # LeakyReLU(1.0): the reference's nn.LeakyReLU(True) (negative slope True == 1)
        self.out_net = nn.Sequential(nn.Linear(32 * length, 256), nn.BatchNorm1d(256), nn.LeakyReLU(1.0),
                                     nn.Linear(256, 128), nn.BatchNorm1d(128), nn.LeakyReLU(1.0),
                                     nn.Linear(128, 32))

    def forward(self, x):
        return self.out_net(self.net(x.transpose(1, 2)).flatten(1))


class Decoder(nn.Module):
    def __init__(self, dim, frames):
        super().__init__()
        self.pre_net = nn.Sequential(nn.Linear(32, 64), nn.BatchNorm1d(64), nn.LeakyReLU(1.0),
                                     nn.Linear(64, 4 * frames))
        self.net = nn.Sequential(nn.ConvTranspose1d(4, 32, 3), nn.BatchNorm1d(32), nn.LeakyReLU(0.2),
                                 nn.ConvTranspose1d(32, 32, 3), nn.BatchNorm1d(32), nn.LeakyReLU(0.2),
                                 nn.Conv1d(32, 32, 3), nn.Conv1d(32, dim, 3))

    def forward(self, f):
        return self.net(self.pre_net(f).view(f.shape[0], 4, -1)).transpose(1, 2)


class EmbeddingNet(nn.Module):
    def __init__(self, dim, frames):
        super().__init__()
        self.pose_encoder = Encoder(dim, frames)
        self.decoder = Decoder(dim, frames)

    def forward(self, x):
        f = self.pose_encoder(x)
        return f, self.decoder(f)


def genea_loss(recon, x):
    loss = (recon - x).abs().mean(dim=(1, 2))
    loss = loss + ((recon[:, 1:] - recon[:, :-1]) - (x[:, 1:] - x[:, :-1])).abs().mean(dim=(1, 2))
    return loss.sum()


def flat(ts):
    return np.concatenate([t.detach().numpy().ravel() for t in ts])


def net():
    dim, frames, batch = 6, 17, 5  # 17: the stride-2 conv floors (17 - 8) / 2
    model = EmbeddingNet(dim, frames)
    with torch.no_grad():  # BN affine parameters away from 1/0 so they are really tested
        for name, p in model.named_parameters():
            if p.dim() == 1 and name.endswith("weight"):
                p.add_(0.2 * torch.randn_like(p))
    bufs = [(n, b) for n, b in model.named_buffers() if not n.endswith("num_batches_tracked")]
    with open(os.path.join(OUT, "net_names.txt"), "w") as f:
        for name, p in list(model.named_parameters()) + bufs:
            f.write(name + " " + " ".join(str(s) for s in p.shape) + "\n")
    save("net_params", flat(model.parameters()))
    x = torch.randn(batch, frames, dim).cumsum(1) * 0.3
    save("net_x", x)
    opt = torch.optim.Adam(model.parameters(), lr=5e-4, betas=(0.5, 0.999))
    model.train()
    feat, recon = model(x)
    loss = genea_loss(recon, x)
    loss.backward()
    save("net_feat", feat)
    save("net_recon", recon)
    save("net_loss", loss.reshape(1))
    save("net_grad", flat(p.grad for p in model.parameters()))
    save("net_buffers", flat(b for _, b in bufs))
    model.eval()  # inference form: the running statistics that forward left, the same weights
    with torch.no_grad():
        save("net_feat_eval", model.pose_encoder(x))
    opt.step()
    save("net_adam", flat(model.parameters()))

def main():
    os.makedirs(OUT, exist_ok=True)
    torch.manual_seed(14)
    layers()
    net()


if __name__ == "__main__":
    main()
