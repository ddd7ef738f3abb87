"""The effort denoiser (skip transformer of temporal, skeletal, EMA, text cross-attention and
feed-forward sub-layers, each x += FiLM_t(Dropout(Sub(LN(x))))) in PyTorch eager, to time one
training step against the C++ implementation with the same sizes, batch and threads.

Usage: /usr/bin/python3 bench/denoiser_step.py DIM HEADS LAYERS BATCH FRAMES THREADS STEPS
Prints: "python denoiser: S s/step, forward+backward F s"
"""
import math
import sys
import time

import torch
import torch.nn as nn

dim, heads, layers, batch, frames, threads, steps = map(int, sys.argv[1:8])
torch.set_num_threads(threads)
G, C, TEXT_LEN, TEXT_DIM = 7, 32, 8, 128


class MHA(nn.Module):
    def __init__(self, d, h, kv=None):
        super().__init__()
        self.h = h
        self.q, self.k, self.v, self.o = nn.Linear(d, d), nn.Linear(kv or d, d), nn.Linear(kv or d, d), nn.Linear(d, d)

    def forward(self, q, kv, pad=None):
        n, lq, d = q.shape
        lk, dh = kv.shape[1], d // self.h
        qh = self.q(q).view(n, lq, self.h, dh).transpose(1, 2)
        kh = self.k(kv).view(n, lk, self.h, dh).transpose(1, 2)
        vh = self.v(kv).view(n, lk, self.h, dh).transpose(1, 2)
        s = qh @ kh.transpose(-2, -1) / math.sqrt(dh)
        if pad is not None:
            s = s.masked_fill(pad.view(n, 1, 1, lk), -1e9)
        return self.o((s.softmax(-1) @ vh).transpose(1, 2).reshape(n, lq, d))


class Block(nn.Module):
    def __init__(self, d, h, skip):
        super().__init__()
        self.temporal, self.skeletal, self.text = MHA(d, h), MHA(d, h), MHA(d, h, TEXT_DIM)
        self.ema_embed, self.region, self.ema_norm, self.ema = nn.Linear(2, d), nn.Parameter(torch.randn(1, G, d) * 0.02), nn.LayerNorm(d), MHA(d, h)
        self.ff = nn.Sequential(nn.Linear(d, 4 * d), nn.GELU(), nn.Linear(4 * d, d))
        self.norms = nn.ModuleList(nn.LayerNorm(d) for _ in range(5))
        self.films = nn.ModuleList(nn.Linear(d, 2 * d) for _ in range(5))
        self.skip = nn.Linear(2 * d, d) if skip else None

    def subs(self, i, x, c):
        b, t, g, d = x.shape
        if i == 0:
            s = x.permute(0, 2, 1, 3).reshape(b * g, t, d)
            pad = c["frame_pad"].unsqueeze(1).expand(b, g, t).reshape(b * g, t)
            return self.temporal(s, s, pad).view(b, g, t, d).permute(0, 2, 1, 3)
        if i == 1:
            s = x.reshape(b * t, g, d)
            return self.skeletal(s, s).view(b, t, g, d)
        if i == 2:
            kv = self.ema_norm(self.ema_embed(c["effort"]) + self.region)
            return self.ema(x.reshape(b, t * g, d), kv).view(b, t, g, d)
        if i == 3:
            return self.text(x.reshape(b, t * g, d), c["text"], c["text_pad"]).view(b, t, g, d)
        return self.ff(x)

    def forward(self, x, c, skip=None):
        if self.skip is not None:
            x = self.skip(torch.cat([x, skip], -1))
        for i in range(5):
            h = nn.functional.dropout(self.subs(i, self.norms[i](x), c), 0.1, self.training)
            scale, shift = self.films[i](nn.functional.silu(c["time"])).chunk(2, -1)
            x = x + h * (1 + scale[:, None, None]) + shift[:, None, None]
        return x


class Denoiser(nn.Module):
    def __init__(self):
        super().__init__()
        self.inp = nn.Sequential(nn.Linear(C, dim), nn.ReLU(), nn.Linear(dim, dim))
        self.time = nn.Sequential(nn.Linear(dim, dim), nn.SiLU(), nn.Linear(dim, dim))
        self.group = nn.Parameter(torch.randn(G, dim) * 0.02)
        self.ins = nn.ModuleList(Block(dim, heads, False) for _ in range(layers // 2))
        self.mid = Block(dim, heads, False) if layers % 2 else None
        self.outs = nn.ModuleList(Block(dim, heads, True) for _ in range(layers // 2))
        self.norm, self.out = nn.LayerNorm(dim), nn.Sequential(nn.Linear(dim, dim), nn.SiLU(), nn.Linear(dim, C))

    def forward(self, z, t, c):
        half = dim // 2
        f = torch.exp(-math.log(10000.0) * torch.arange(half) / half)
        emb = lambda p: torch.cat([torch.cos(p[:, None] * f), torch.sin(p[:, None] * f)], 1)
        c = dict(c, time=self.time(emb(t.float())))
        x = self.inp(z) + emb(torch.arange(z.shape[1]).float()).view(1, -1, 1, dim) + self.group
        skips = []
        for b in self.ins:
            x = b(x, c)
            skips.append(x)
        if self.mid is not None:
            x = self.mid(x, c)
        for b in self.outs:
            x = b(x, c, skips.pop())
        return self.out(self.norm(x))


torch.manual_seed(0)
model = Denoiser()
opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
tp = frames // 4
z = torch.randn(batch, tp, G, C)
cond = {"effort": torch.ones(batch, G, 2), "frame_pad": torch.zeros(batch, tp, dtype=torch.bool),
        "text": torch.randn(batch, TEXT_LEN, TEXT_DIM), "text_pad": torch.zeros(batch, TEXT_LEN, dtype=torch.bool)}
t = torch.randint(0, 1000, (batch,))


def step():
    opt.zero_grad()
    model(z, t, cond).pow(2).mean().backward()
    opt.step()


def forward_backward():
    opt.zero_grad()
    model(z, t, cond).pow(2).mean().backward()


def per_call(fn):
    """Median wall time of `steps` calls after one warm-up, as the C++ side measures it."""
    fn()
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return sorted(times)[len(times) // 2]


full, fb = per_call(step), per_call(forward_backward)
print(f"python denoiser: {full:.4f} s/step, forward+backward {fb:.4f} s")
