# Default configuration: every scene of the paper at a fidelity that runs in
# minutes on a 2-core workstation.  `snakemake -j2` (or `make run`) runs it.
# Numbers use YAML floats with an explicit exponent sign (1.31e+10): PyYAML
# reads 1.31e10 as a string, which the schema then refuses.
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
    E: 1.31e+9         # 10x softer than the paper (see bench/ for what it costs)
    dt_factor: 20      # 20x the paper's step, below the Rayleigh step
    max_overlap_d: 0.05

ranks: 1               # MPI ranks per LAMMPS run; -j2 then runs two cases at once

scenes:
  acceleration:
    description: "Figure 3: v_COM(t) on the slope for several thicknesses"
    fidelity: fast
    stages: slope
    slope_stop: duration
    duration_s: 60
    h_d: [12, 24]      # thicker layers need stiffer grains (overlap > 5 % d at 48 d)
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
