# The steady window study (bench/lrobench/performance/steady_window.py, issue 20.4): Figure 3's 48 d
# layer at the paper set's production fidelity followed for a fixed 140 s (past its measured steady
# stops of 108-136 s), so that the steady test can be replayed on each COM series for several
# steady_min_T.  Run with the project workflow:
#   .venv/bin/snakemake --configfile bench/config/steady_window.yaml --directory bench/raw/steady_window -j1 \
#     results/acceleration/h48_s{1,2,3}/com.h5
#   cd bench && ../.venv/bin/python -m lrobench.performance.steady_window raw/steady_window config/steady_window.yaml \
#     --csv results/steady_window.csv --md results/steady_window.md
material:
  d: 0.1
  poisson: 0.235
  rho_p: 2500.0
  mu_gg: 0.5
  damping: viscoelastic
  gamma: 0.8
  g: 9.81
fidelities:
  production:
    E: 1.31e10
    dt_factor: 40
    pair_style: gran/hertz/history
    skin_d: 0.6
    max_overlap_d: 0.05
ranks: 1
scenes:
  acceleration:
    description: Figure 3's 48 d layer followed for a fixed 140 s (the steady window
      study)
    fidelity: production
    stages: slope
    slope_stop: duration
    duration_s: 140
    h_d:
    - 48
    theta:
    - 17
    width_d:
    - 96
    seed:
    - 1
    - 2
    - 3
    outputs:
      com_every_s: 0.2
