# The paper's own settings (Parez & Aharonov 2015, section 2.1): E = 1.31e10 Pa,
# time step 0.1*d*sqrt(rho_p/E), periodic width 96 d, h = 12-96 d, theta = 17-25 deg.
# Hours to days of CPU per case on a workstation: a cluster job
# (snakemake --profile profiles/slurm --configfile config/paper.yaml).
material:
  d: 0.1
  poisson: 0.235
  rho_p: 2500.0
  mu_gg: 0.5
  damping: viscoelastic
  gamma: 0.8
  g: 9.81

fidelities:
  paper:
    E: 1.31e10
    dt_factor: 1
    max_overlap_d: 0.05

ranks: 2

scenes:
  acceleration:
    description: "Figure 3: h = 2.4-9.6 m at theta = 17 deg"
    fidelity: paper
    stages: slope
    slope_stop: duration
    duration_s: 200
    h_d: [24, 48, 72, 96]
    theta: [17]
    width_d: [96]
    outputs: {com_every_s: 0.1}
  deceleration:
    description: "Figure 4: the thickest layer decelerating on the flat plane"
    fidelity: paper
    stages: slope+flat
    slope_stop: distance
    duration_s: 300
    flat_max_s: 60
    h_d: [96]
    theta: [17]
    H_com: [50]
    width_d: [96]
    outputs: {com_every_s: 0.05, profiles_every_s: 0.5}
  runout:
    description: "Figure 5: flat-plane distance against exit kinetic energy"
    fidelity: paper
    stages: slope+flat
    slope_stop: distance
    duration_s: 300
    flat_max_s: 60
    h_d: [24, 48, 96]
    theta: [17, 19, 21]
    H_com: [5, 20, 50]
    width_d: [96]
    outputs: {com_every_s: 0.05}
  steady:
    description: "Calibration of mu(I): steady flows at several angles"
    fidelity: paper
    stages: slope
    slope_stop: steady
    duration_s: 400      # the steady window is 5 T = 78 s at 48 d
    h_d: [48]
    theta: [17, 18, 19, 20, 21, 22]
    width_d: [96]
    outputs: {com_every_s: 0.1, profiles_every_s: 0.1, profiles_average: window}
