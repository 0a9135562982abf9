#!/usr/bin/env python3
"""Write tests/data/fe_goldens.json: scipy.sparse.linalg.eigsh reference eigenvalues of the
FE table matrices (issue #21), read by tests/fe_plate.rs.

Run from the repository root:  python3 tests/data/make_fe_goldens.py [--time]
Needs numpy and scipy (only to regenerate; the Rust tests read the committed JSON) and cargo:
the matrices are exported as Matrix Market by `cargo run --release --example fe_export`,
so scipy sees exactly the matrices slipsim assembles.

With --time it instead times eigsh (shift-invert, the same shift, 50 modes) on the
63,654-DOF Kimball table, single-threaded, next to slipsim's own solve printed by the
example, and prints both.
"""
import json
import os
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.io  # noqa: E402
import scipy.sparse.linalg as sla  # noqa: E402

CASES = [("small-free", 30), ("small-ss", 20)]


def export(case, count, tmp):
    out = subprocess.run(
        ["cargo", "run", "--release", "-q", "-j", "1", "--example", "fe_export", "--", case, tmp, str(count)],
        check=True, capture_output=True, text=True,
    ).stdout
    info = json.loads(out.strip().splitlines()[-1])
    k = scipy.io.mmread(os.path.join(tmp, f"{case}-K.mtx")).tocsc()
    m = scipy.io.mmread(os.path.join(tmp, f"{case}-M.mtx")).tocsc()
    return info, k, m


def goldens():
    out = {"scipy": scipy.__version__, "numpy": np.__version__, "cases": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for case, count in CASES:
            info, k, m = export(case, count, tmp)
            v0 = np.ones(k.shape[0])  # deterministic start vector
            lam = sla.eigsh(k, k=count, M=m, sigma=info["shift"], which="LM", v0=v0,
                            tol=1e-14, return_eigenvectors=False)
            out["cases"][case] = {
                "dof": int(k.shape[0]),
                "trace_k": float(k.diagonal().sum()),
                "trace_m": float(m.diagonal().sum()),
                "shift": info["shift"],
                "lambda": sorted(float(x) for x in lam),
            }
    path = os.path.join("tests", "data", "fe_goldens.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", path)


def timing():
    with tempfile.TemporaryDirectory() as tmp:
        info, k, m = export("kimball-64k", 50, tmp)
        t0 = time.perf_counter()
        lam = sla.eigsh(k, k=50, M=m, sigma=info["shift"], which="LM", v0=np.ones(k.shape[0]),
                        return_eigenvectors=True)[0]
        t = time.perf_counter() - t0
        lam = np.sort(lam)
        ours = np.array(info["lambda"])
        elastic = ours > 1.0
        rel = np.max(np.abs(lam[elastic] - ours[elastic]) / ours[elastic])
        print(json.dumps({"dof": info["dof"], "slipsim_eigen_s": info["eigen_s"], "scipy_eigsh_s": round(t, 3),
                          "ratio_scipy_over_slipsim": round(t / info["eigen_s"], 2),
                          "max_rel_diff_elastic": rel, "slipsim_peak": info["peak"]}))


if __name__ == "__main__":
    timing() if "--time" in sys.argv else goldens()
