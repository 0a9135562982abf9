#!/usr/bin/env python3
"""Time scipy.signal.welch on the benchmark's problem (benches/welch.rs): 10^7 samples,
nperseg 4096, 50 % overlap, Hann, density. Prints the best and median of several runs."""
import statistics
import time

import numpy as np
import scipy
import scipy.signal as sig

FS = 8192.0
LEN = 10_000_000
NPERSEG = 4096
REPEATS = 7

x = np.random.default_rng(4).standard_normal(LEN)
sig.welch(x[:100_000], FS, nperseg=NPERSEG, noverlap=NPERSEG // 2)  # warm up
times = []
for _ in range(REPEATS):
    t0 = time.perf_counter()
    sig.welch(x, FS, nperseg=NPERSEG, noverlap=NPERSEG // 2)
    times.append(time.perf_counter() - t0)
print(f"scipy {scipy.__version__} numpy {np.__version__}: welch 1e7 samples, nperseg {NPERSEG}: "
      f"best {min(times) * 1e3:.1f} ms, median {statistics.median(times) * 1e3:.1f} ms")
