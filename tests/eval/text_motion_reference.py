#!/usr/bin/env python3
"""Reference values for framework/eval/frechet.cpp and elasticity.cpp from independent
implementations (Debian's python3-numpy and python3-scipy): FID as T2M computes it
(scipy.linalg.sqrtm of the covariance product, real part), and the seed-fixed-effects slope as a
least-squares fit with one dummy column per seed (numpy.linalg.lstsq). One JSON object per line."""
import json
import numpy as np
from scipy import linalg

rng = np.random.default_rng(20261218)


def fid(a, b):
    mu1, mu2 = a.mean(0), b.mean(0)
    s1, s2 = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    covmean = linalg.sqrtm(s1.dot(s2))
    if np.iscomplexobj(covmean):
        covmean = covmean.real
    return float(((mu1 - mu2) ** 2).sum() + np.trace(s1) + np.trace(s2) - 2 * np.trace(covmean))


for n1, n2, d, shift in [(40, 50, 6, 0.3), (30, 30, 4, 0.0), (12, 20, 16, 1.0)]:
    a = rng.normal(size=(n1, d)).astype(np.float32)
    b = (rng.normal(size=(n2, d)) * 1.5 + shift).astype(np.float32)
    print(json.dumps({"fid_a": a.tolist(), "fid_b": b.tolist(), "fid": fid(a.astype(float), b.astype(float))}))

scales = np.array([0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3])
for slope, noise in [(0.8, 0.05), (0.0, 0.1), (-0.3, 0.02)]:
    x, y, g = [], [], []
    for seed in range(3):
        base = rng.normal()
        for s in scales:
            x.append(float(np.log(s)))
            y.append(float(base + slope * np.log(s) + noise * rng.normal()))
            g.append(seed)
    x, y, g = np.array(x), np.array(y), np.array(g)
    design = np.column_stack([x] + [(g == k).astype(float) for k in range(3)])
    coef = np.linalg.lstsq(design, y, rcond=None)[0]
    print(json.dumps({"x": x.tolist(), "y": y.tolist(), "group": g.tolist(), "slope": float(coef[0])}))
