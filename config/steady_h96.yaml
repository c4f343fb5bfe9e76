# One 96 d steady flow at 17 deg (issue: the steady test of a 96 d layer waits long enough):
#   snakemake -j1 results/steady/h96/com.h5 --configfile config/steady_h96.yaml
# Its stop (docs/default_run/steady_h96.json) is compared with the default calibration.
fidelities:
  fast: {E: 1.31e10, dt_factor: 40, pair_style: gran/hertz/history, skin_d: 0.6, max_overlap_d: 0.05}
scenes:
  steady:
    description: "one 96 d steady run: the steady test waits >= 5 T (220 s)"
    fidelity: fast
    stages: slope
    slope_stop: steady
    steady_tol: 0.02
    duration_s: 600
    h_d: [96]
    theta: [17]
    width_d: [48]
    outputs: {com_every_s: 0.1, profiles_every_s: 0.1, profiles_average: window}
