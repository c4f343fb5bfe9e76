# Width convergence of the steady incline flows (issue 18 item 5, docs/calibration.md "Width"):
# the periodic width at which the steady v_inf of a layer no longer changes.  The calibration's
# steady flows run 48 d wide (config/paper.yaml, scene steady), Figures 3-5 96 d wide; the same
# layer at 24, 48, 96 and 192 d, 3 seeds each, at the calibration's numerics and stop (steady test,
# steady_tol 0.02), with window-averaged profiles (the plateau slip velocity u_b):
#   snakemake -j2 width_convergence --configfile config/width.yaml
# 48 d thick at 17 deg (Figure 3's angle) and 24 d thick at 19 deg: at 17 deg a 24 d layer is near
# h_stop and some packings come to rest (config/paper.yaml, scene acceleration), which a steady run
# cannot survive; 19 deg is a calibration angle where every 24 d packing tried has flowed.
# The table (docs/width/width_convergence.{csv,md}, analysis.science.width_convergence) holds each
# width's v_inf, u_b and solid fraction with 95 % Student-t intervals, and its difference from the
# widest box, paired by nothing (independent packings): Welch intervals.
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
    skin_d: 0.6        # as config.yaml's fast (fewer rebuilds at speed; lammps_inputs/README.md)
    max_overlap_d: 0.05
  repose:
    E: 1.31e10
    dt_factor: 20
    pair_style: gran/hertz/history
    skin_d: 0.3        # slow layers at half the step: few rebuilds, the small skin is cheaper
    max_overlap_d: 0.05

ranks: 1

scenes:
  width_h24:
    description: "Width convergence: 24 d at 19 deg, 24-192 d wide, 3 seeds, until steady (as the calibration's steady flows)"
    fidelity: repose              # as the calibration's 24 d flows (config/paper.yaml: fidelity_by_h {24: repose})
    stages: slope
    slope_stop: steady
    steady_tol: 0.02
    duration_s: 400
    h_d: [24]
    theta: [19]
    width_d: [24, 48, 96, 192]
    seed: [1, 2, 3]
    outputs: {com_every_s: 0.1, profiles_every_s: 0.1, profiles_average: window}
  width_h48:
    description: "Width convergence: 48 d at 17 deg (Figure 3's angle), 24-192 d wide, 3 seeds, until steady"
    fidelity: production
    stages: slope
    slope_stop: steady
    steady_tol: 0.02
    duration_s: 500
    h_d: [48]
    theta: [17]
    width_d: [24, 48, 96, 192]
    seed: [1, 2, 3]
    outputs: {com_every_s: 0.1, profiles_every_s: 0.1, profiles_average: window}
