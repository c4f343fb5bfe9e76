"""Benchmark: 50-mode series of Eq. 8 on 1000 y x 1000 t points (one core).

Run:  .venv/bin/python bench/bench_theory.py
"""
import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

import theory as th  # noqa: E402


def cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def timeit(f, repeat=7):
    f()  # warm-up (BLAS init, kappa cache, Gauss nodes)
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts)


def main():
    rh = th.Rheology()
    h, d, theta = 5.0, 0.1, 35.0
    T = th.acceleration_time(h, d, theta, rh)
    y = np.linspace(0.0, h, 1000)
    t = np.linspace(0.0, 5 * T, 1000)
    full = lambda: th.velocity_profile(y[:, None], t[None, :], h, d, theta, rh, n_modes=50)  # noqa: E731
    s = th.mode_series(h, d, theta, rh, n_modes=50)
    grid = lambda: s.grid(y, t)  # noqa: E731
    build = lambda: th.mode_series(h, d, theta, rh, n_modes=50)  # noqa: E731
    print(f"machine: {os.cpu_count()} cores, CPU: {cpu_model()}, python {platform.python_version()}, "
          f"numpy {np.__version__}, threads pinned to 1 (OMP/OPENBLAS/MKL_NUM_THREADS)")
    for name, f in (("velocity_profile, 1000 y x 1000 t, 50 modes (coefficients + evaluation)", full),
                    ("ModeSeries.grid only (modes[y,n] @ exp(-t/T_n)[n,t])", grid),
                    ("mode_series build only (b_n by quadrature)", build)):
        med, mn = timeit(f)
        print(f"{name}: median {med * 1e3:.1f} ms, min {mn * 1e3:.1f} ms (7 runs)")
    v = full()
    assert v.shape == (1000, 1000) and np.all(np.isfinite(v))


if __name__ == "__main__":
    main()
