# Overlay of config/paper.yaml: the paper's whole matrix, beyond the two-hour set.
#   snakemake -j2 --configfile config/paper.yaml config/paper_full.yaml
# Adds h = 72 d and the third 96 d seed to Figure 3, the 96 d runout points from H_COM = 20 m,
# 5 seeds for the d and g sweeps, 96 d steady flows in the calibration and a held-out steady
# flow.  About four more hours on two cores at the speed measured for 96 d x 96 d layers
# (bench/results/paper_run.json); results already made by config/paper.yaml are kept.
scenes:
  acceleration:
    h_d: [24, 48, 72, 96]
    exclude: []
  runout_thick:
    H_com: [0.5, 20]
  runout_d:
    seed: [1, 2, 3, 4, 5]
  runout_g:
    seed: [1, 2, 3, 4, 5]
  steady:
    h_d: [24, 48, 96]
  steady_holdout:
    description: "A steady flow the calibration does not see"
    fidelity: production
    stages: slope
    slope_stop: steady
    steady_tol: 0.02
    duration_s: 400
    h_d: [72]
    theta: [18]
    width_d: [48]
    outputs: {com_every_s: 0.1, profiles_every_s: 0.1, profiles_average: window}
