#!/usr/bin/env python3
"""Goldens for tests/modalfit.rs: modes identified by sdypy-EMA (an independent LSCF + LSFD
implementation, https://github.com/sdypy/sdypy-EMA) from the committed data file.

    python3 tests/goldens/make_modal_goldens.py    # (re)write tests/goldens/sdypy_ema.json

The data file tests/goldens/modal_default_1pct.csv is written by the ignored Rust test
`write_golden_data` (slipsim's default model, 8 channels per unit armature acceleration,
10-2200 Hz at 2 Hz, 1 % proportional complex noise). sdypy-EMA runs its own LSCF up to order
60 (pol_order_high = 30, its orders step by 2), picks the stable poles closest to the
approximate frequencies below (its `select_closest_poles`) and fits the modal constants with
its LSFD (accelerance form, lower and upper residuals). Tested with sdypy-EMA 0.31.0 and
numpy 2.4; the tests never need Python.
"""
import json
import os

import numpy as np
from sdypy import EMA

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "modal_default_1pct.csv")
OUT = os.path.join(HERE, "sdypy_ema.json")

# Starting guesses for sdypy's pole picking: the excited fixed-base modes of the default model
# (slipsim::modal::driven), rounded to 1 Hz.
APPROX_HZ = [422.0, 1499.0, 1668.0, 1859.0, 1969.0]


def read(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = np.array([[float(v) for v in line.split(",")] for line in f if line.strip()])
    assert header[0] == "frequency_hz"
    names, cols = [], []
    for j in range(1, len(header), 2):
        resp_ref, quantity, part = header[j].rsplit(":", 2)
        assert part == "re" and header[j + 1] == f"{resp_ref}:{quantity}:im"
        names.append(resp_ref)
        cols.append(rows[:, j] + 1j * rows[:, j + 1])
    return rows[:, 0], names, np.array(cols)


def main():
    freq, names, frf = read(DATA)
    model = EMA.Model(frf=frf, freq=freq, lower=freq[0], upper=freq[-1], pol_order_high=30,
                      frf_form="accelerance")
    model.get_poles(method="lscf", show_progress=False)
    model.select_closest_poles(APPROX_HZ, f_window=50)
    _, A = model.get_constants(method="lsfd", whose_poles="own")
    n = len(APPROX_HZ)
    out = {
        "tool": "sdypy-EMA",
        "version": getattr(EMA, "__version__", "unknown"),
        "data": os.path.basename(DATA),
        "frfs": names,
        "approx_hz": APPROX_HZ,
        "frequency_hz": [float(v) for v in model.nat_freq],
        "damping_ratio": [float(v) for v in model.nat_xi],
        # Modal constants (accelerance form), per mode, per FRF: [re, im].
        "modal_constants": [[[float(A[o, r].real), float(A[o, r].imag)] for o in range(len(names))]
                            for r in range(n)],
    }
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    for r in range(n):
        print(f"mode {r + 1}: {out['frequency_hz'][r]:.3f} Hz, zeta {out['damping_ratio'][r]:.5f}")


if __name__ == "__main__":
    main()
