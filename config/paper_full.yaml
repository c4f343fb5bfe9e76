# Overlay of config/paper.yaml: beyond the paper's figures.
#   snakemake -j2 --configfile config/paper.yaml config/paper_full.yaml
# Adds 96 d steady flows in the calibration and a held-out steady flow (the 96 d runout points
# from H_COM = 20 m are in config/paper.yaml: scene runout_H20).  Hours more on two cores at the speed measured for
# 96 d x 96 d layers (bench/results/paper_cost_check.csv); results already made by
# config/paper.yaml are kept.
scenes:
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
