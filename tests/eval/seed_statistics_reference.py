#!/usr/bin/env python3
"""Reference values for the quality table's statistics from an independent implementation
(Debian's python3-scipy): the Student-t 95 % interval of a mean (scipy.stats.t.interval) and
Welch's t-test (scipy.stats.ttest_ind with equal_var=False). One JSON object per line."""
import json
import numpy as np
from scipy import stats

samples = [[0.043, 0.080], [0.043, 0.080, 0.048], [1, 2, 3], [0.951, 0.904, 0.93, 0.962, 0.941],
           [0.0213, 0.0222, 0.0219, 0.0241]]
for x in samples:
    x = np.asarray(x, float)
    lo, hi = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=stats.sem(x))
    print(json.dumps({"values": x.tolist(), "mean": float(x.mean()), "half": float((hi - lo) / 2),
                      "sd": float(x.std(ddof=1))}))
pairs = [([0.043, 0.080, 0.048], [0.069, 0.069, 0.075]), ([0.115, 0.101, 0.120], [0.043, 0.080, 0.048]),
         ([1.0, 2.0, 3.0, 4.0], [2.5, 3.5, 4.5]), ([0.3, 0.31], [0.2, 0.25, 0.22, 0.24, 0.21])]
for a, b in pairs:
    a, b = np.asarray(a, float), np.asarray(b, float)
    r = stats.ttest_ind(a, b, equal_var=False)
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    print(json.dumps({"a": a.tolist(), "b": b.tolist(), "t": float(r.statistic), "p": float(r.pvalue), "df": float(df)}))
