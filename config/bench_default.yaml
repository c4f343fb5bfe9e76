# PROPOSED default configuration (docs/performance.md): the paper's stiffness at
# 40x its time step.  Same scenes as config/config.yaml, plus h = 48 d in the
# acceleration scene (the overlap now passes).  Run:
#   cd /tmp/bench_default && snakemake -s /work/main/Snakefile --configfile /work/main/config/bench_default.yaml -j2
material:
  d: 0.1               # mean grain diameter [m]
  poisson: 0.235
  rho_p: 2500.0        # [kg/m^3]
  mu_gg: 0.5           # grain-grain friction
  damping: viscoelastic
  gamma: 0.8           # paper's normal damping, in units of d*sqrt(rho_p*E)
  g: 9.81

fidelities:
  fast:
    E: 1.31e10         # the paper's: softer grains flow 5-14 % faster and overlap more (docs/performance.md)
    dt_factor: 40      # 40x the paper's step: v_COM within the seed scatter; stable up to 60 at 24-48 d
    max_overlap_d: 0.05

ranks: 1               # MPI ranks per LAMMPS run; -j2 then runs two cases at once

scenes:
  acceleration:
    description: "Figure 3: v_COM(t) on the slope for several thicknesses"
    fidelity: fast
    stages: slope
    slope_stop: duration
    duration_s: 60
    h_d: [12, 24, 48]  # largest overlap ~2.5 % d at 48 d with the paper's E
    theta: [17]
    width_d: [48]
    outputs: {com_every_s: 0.1}
  deceleration:
    description: "Figure 4: velocity profiles decaying on the flat plane"
    fidelity: fast
    stages: slope+flat
    slope_stop: distance
    duration_s: 60
    h_d: [24]
    theta: [20]
    H_com: [5]
    width_d: [48]
    outputs: {com_every_s: 0.05, profiles_every_s: 0.25}
  runout:
    description: "Figure 5: flat-plane distance against exit kinetic energy"
    fidelity: fast
    stages: slope+flat
    slope_stop: distance
    duration_s: 60
    h_d: [24]
    theta: [18, 20]
    H_com: [1, 4]
    width_d: [48]
    outputs: {com_every_s: 0.05}
  steady:
    description: "Calibration of mu(I): steady flows at several angles"
    fidelity: fast
    stages: slope
    slope_stop: steady
    steady_tol: 0.01
    steady_window_s: 4
    duration_s: 80
    h_d: [24]
    theta: [17, 18, 19, 20]
    width_d: [48]
    outputs: {com_every_s: 0.1, profiles_every_s: 1.0}
