#!/usr/bin/env python3
"""Reference values for framework/eval/spearman.cpp from an independent implementation
(Debian's python3-scipy): rho and the t-approximation p of scipy.stats.spearmanr, and the exact
two-sided p of scipy.stats.permutation_test over every pairing. One JSON object per line."""
import json
import numpy as np
from scipy import stats, special

scales = [0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3]
cases = [
    (scales, [0.010, 0.012, 0.011, 0.015, 0.016, 0.020, 0.019]),
    (scales, [0.09, 0.08, 0.085, 0.05, 0.04, 0.045, 0.01]),
    (scales, [3, 1, 4, 1, 5, 9, 2]),
    (scales, [1, 2, 3, 4, 5, 6, 7]),
    ([1, 2, 3, 4, 5], [2, 1, 4, 3, 5]),
    ([0.7, 0.7, 1.0, 1.0, 1.3, 1.3, 1.3], [0.2, 0.1, 0.3, 0.5, 0.4, 0.6, 0.55]),
    (sorted(scales * 3), [0.012, 0.015, 0.011, 0.016, 0.013, 0.012, 0.018, 0.014, 0.020, 0.019, 0.022, 0.017,
                          0.021, 0.025, 0.019, 0.026, 0.024, 0.023, 0.029, 0.027, 0.031]),
    (sorted(scales * 3), [5, 3, 4, 1, 2, 6, 3, 2, 5, 4, 4, 1, 6, 2, 3, 5, 1, 4, 2, 6, 3]),
]
for x, y in cases:
    x, y = np.asarray(x, float), np.asarray(y, float)
    r = stats.spearmanr(x, y)
    out = {"x": x.tolist(), "y": y.tolist(), "rho": float(r[0]), "p_t": float(r[1])}
    if len(x) <= 9:
        res = stats.permutation_test((y,), lambda yy: stats.spearmanr(x, yy)[0], permutation_type="pairings",
                                     alternative="two-sided", n_resamples=np.inf)
        out["p_exact"] = float(res.pvalue)
    print(json.dumps(out))
for a, b, x in [(2.5, 0.5, 0.3), (10, 0.5, 0.9), (0.5, 0.5, 0.01), (9.5, 0.5, 0.7)]:
    print(json.dumps({"a": a, "b": b, "x": x, "betainc": float(special.betainc(a, b, x))}))
