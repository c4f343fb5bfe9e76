# The stress tensor inside one steady incline flow, measured as plane shear measures it (LAMMPS's
# virial, per depth bin): a diagnostic of docs/plane_shear.md, "Plane shear against the incline".
# The calibration's 48 d flows at 17 and 19 deg (config/paper.yaml, scene steady: 48 d wide, fidelity
# production = the values of config.yaml's fast, whose settled packing h48_w48_s1 it starts from).
#   python -m analysis.science.calibration.incline_stress run config/incline_stress.yaml steady h48_theta19 RUN_DIR
#   python -m analysis.science.calibration.incline_stress reduce config/incline_stress.yaml steady h48_theta19 RUN_DIR \
#       docs/plane_shear/incline_stress_h48_theta19.csv
# (and the same for h48_theta17; ~3-5 CPU-minutes of LAMMPS each on one core: 2364 grains, 150 s of flow at 19 deg)
material:
  d: 0.1
  poisson: 0.235
  rho_p: 2500.0
  mu_gg: 0.5
  damping: viscoelastic
  gamma: 0.8
  g: 9.81
fidelities:
  fast:
    E: 1.31e10
    dt_factor: 40
    pair_style: gran/hertz/history
    skin_d: 0.6
    max_overlap_d: 0.05
ranks: 1
scenes:
  steady:
    description: "48 d x 48 d at 17 and 19 deg until steady, with stress profiles (issue 18 diagnostic)"
    fidelity: fast
    stages: slope
    slope_stop: steady
    steady_tol: 0.02
    duration_s: 300
    h_d: [48]
    theta: [17, 19]
    width_d: [48]
    seed: [1]
    outputs: {com_every_s: 0.1, profiles_every_s: 0.1, profiles_average: window}
