#!/usr/bin/env python3
"""Reference DDIM trajectories for tests/torch/diffusion_test.cpp, written from the method
(Song et al. 2021, eta 0; v-prediction, Salimans & Ho 2022; classifier-free guidance) on
Debian's python3-torch, independently of the C++ sampler: scaled-linear betas over 1000
steps, "leading" timesteps, and the last step landing on the predicted x0. The velocity model is
analytic and nonlinear in z and t, so every intermediate update shows in the result.
Prints one JSON object per line: the guidance weight, the step count and the flattened result."""
import json
import torch

torch.set_default_dtype(torch.float64)
T, b0, b1 = 1000, 0.00085, 0.012
betas = torch.linspace(b0 ** 0.5, b1 ** 0.5, T) ** 2
abar = torch.cumprod(1 - betas, 0)


def velocity(z, t, conditional):
    s = t / T
    if conditional:
        return torch.tanh(z) * (0.5 + s) + 0.1 * torch.sin(3 * z) - 0.2 * s * z
    return 0.3 * z - 0.05 * torch.cos(z) * s


def ddim(z, steps, w):
    stride = T // steps
    ts = [i * stride for i in reversed(range(steps))]
    for i, t in enumerate(ts):
        v_c = velocity(z, t, True)
        v = v_c if w == 1 else velocity(z, t, False) + w * (v_c - velocity(z, t, False))
        a, s = abar[t].sqrt(), (1 - abar[t]).sqrt()
        x0 = a * z - s * v
        eps = s * z + a * v
        if i + 1 < len(ts):
            p = ts[i + 1]
            z = abar[p].sqrt() * x0 + (1 - abar[p]).sqrt() * eps
        else:
            z = x0
    return z


z_T = torch.sin(torch.arange(24.0) * 0.7).reshape(2, 3, 4) * 1.5
for w, steps in [(1.0, 1), (1.0, 10), (2.5, 1), (2.5, 10)]:
    print(json.dumps({"guidance": w, "steps": steps, "z": ddim(z_T.clone(), steps, w).flatten().tolist()}))
