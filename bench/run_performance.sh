#!/bin/sh
# Regenerate every performance / stability result of docs/performance.md.
# Run from the repository root:  sh bench/run_performance.sh
# Serial: one LAMMPS process at a time (lock file), except `scaling.py --ranks`,
# which runs one 2-rank job and two 1-rank jobs at once for ~15 s.
# Cached runs (bench/results/runs/, bench/results/stability_runs/) are reused:
# delete them to rerun.  From scratch: ~45 min of one core (reference: ~25 min).
set -e
cd "$(dirname "$0")"
PY=../.venv/bin/python
$PY run_tradeoff.py all          # trade-off runs (reference first)
$PY stability_scan.py            # stability map  -> results/stability.csv, stability_boundary.csv, stability.png
$PY scaling.py --ranks           # cost vs h, W; ranks vs jobs -> results/scaling.csv, ranks.csv
$PY fit_stability.py             # constants of analysis/stability.py -> results/stability_fit.json
$PY tradeoff_table.py            # results/pareto.csv, pareto.png, pareto.md
$PY long_check.py                # results/long_check.csv (30 s of flow, 3 seeds x 4 settings)
