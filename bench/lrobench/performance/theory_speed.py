"""Speed of the analytic model: the 50-mode series of Eq. 8 on n_y x n_t points (one thread).

No LAMMPS.  The BLAS/OpenMP thread variables must be set before numpy is
imported, so this study runs the timing in a child Python process with them
pinned to 1, and reports the median and minimum over ``repeat`` runs.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

from lrobench.tables import machine, now_utc, write_csv

_TIMER = r"""
import json, statistics, sys, time
import numpy as np
import theory as th
n_y, n_t, repeat = (int(a) for a in sys.argv[1:4])
rh = th.Rheology()
h, d, theta = 5.0, 0.1, 35.0
T = th.acceleration_time(h, d, theta, rh)
y = np.linspace(0.0, h, n_y)
t = np.linspace(0.0, 5 * T, n_t)
series = th.mode_series(h, d, theta, rh, n_modes=50)
tasks = {
    "velocity_profile (coefficients + evaluation)":
        lambda: th.velocity_profile(y[:, None], t[None, :], h, d, theta, rh, n_modes=50),
    "ModeSeries.grid (evaluation only)": lambda: series.grid(y, t),
    "mode_series (coefficients only)": lambda: th.mode_series(h, d, theta, rh, n_modes=50),
}
out = []
for name, f in tasks.items():
    f()  # warm-up: BLAS start-up, kappa cache, Gauss nodes
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter(); f(); times.append(time.perf_counter() - t0)
    out.append({"task": name, "median_ms": 1e3 * statistics.median(times), "min_ms": 1e3 * min(times)})
print(json.dumps(out))
"""


def theory_speed_csv(csv, n_y: int, n_t: int, repeat: int, log=None) -> None:
    """Snakemake step: time the series and write one row per task (with the load average)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    load = os.getloadavg()[0]
    proc = subprocess.run([sys.executable, "-c", _TIMER, str(n_y), str(n_t), str(repeat)],
                          capture_output=True, text=True, env=env, check=False)
    if proc.returncode:
        raise RuntimeError(f"theory_speed: the timing process failed:\n{proc.stderr[-3000:]}")
    rows = [{**r, "n_y": n_y, "n_t": n_t, "n_modes": 50, "repeat": repeat, "threads": 1,
             "load_1min": load, "date": now_utc(), "machine": machine()}
            for r in json.loads(proc.stdout.strip().splitlines()[-1])]
    write_csv(csv, rows)
