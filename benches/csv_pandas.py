#!/usr/bin/env python3
"""pandas' C parser on a time-history CSV, the yardstick of issue 22 item 11.

Usage: python3 benches/csv_pandas.py PATH [RUNS]

Times `pd.read_csv(PATH)` with the C engine and pandas' default float precision, and with
float_precision="round_trip" (the correctly rounded mode, comparable to ours), each after one
warm-up read, over RUNS runs (default 15), and prints the best and median in ms. (From pandas
3.1 on, every float_precision uses one converter and the argument is deprecated; its warning
is silenced here. Before 3.1 the default was a faster converter that was not always
correctly rounded.) Compare with `cargo bench --bench csv` (csv/read_and_parse reads
the same path; csv/parse_time_csv parses text already in memory). pandas runs on one thread.
"""

import statistics
import sys
import time
import warnings

import pandas as pd


def measure(path, runs, **kwargs):
    pd.read_csv(path, engine="c", **kwargs)  # warm-up (page cache, imports)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        df = pd.read_csv(path, engine="c", **kwargs)
        times.append(time.perf_counter() - t0)
        del df
    return min(times) * 1e3, statistics.median(times) * 1e3


def main():
    warnings.filterwarnings("ignore", message=".*float_precision.*")
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    path = sys.argv[1]
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 15
    if runs < 1:
        sys.exit("RUNS must be at least 1")
    print(f"pandas {pd.__version__}, {path}, {runs} runs each")
    for label, kwargs in [
        ("default", {}),
        ("round_trip", {"float_precision": "round_trip"}),
    ]:
        best, median = measure(path, runs, **kwargs)
        print(f"pandas read_csv c {label:<10} best {best:7.1f} ms  median {median:7.1f} ms")


if __name__ == "__main__":
    main()
