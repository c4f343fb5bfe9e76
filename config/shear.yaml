# Plane shear at imposed normal stress: mu(I) and phi(I) of the incline's grains
# (docs/plane_shear.md).  `snakemake -j2 shear_all --configfile config/shear.yaml`
material:
  d: 0.1               # mean grain diameter [m]
  poisson: 0.235
  rho_p: 2500.0        # [kg/m^3]
  mu_gg: 0.5           # grain-grain friction
  damping: viscoelastic
  gamma: 0.8           # paper's normal damping, in units of d*sqrt(rho_p*E)
  g: 9.81              # (no gravity in the shear cell)

fidelities:
  fast:                # as in config/config.yaml: the incline's fidelity
    E: 1.31e10
    dt_factor: 40
    pair_style: gran/hertz/history
    max_overlap_d: 0.05
  fast_dt10:           # the same at a quarter of the step (the time-step check of docs/plane_shear.md)
    E: 1.31e10
    dt_factor: 10
    pair_style: gran/hertz/history
    max_overlap_d: 0.05

shear:
  plane_shear:
    description: "mu(I), phi(I): Lees-Edwards cell of 400 grains at P = 20 kPa, I = 3.6e-4 - 0.3"
    fidelity: fast
    # 12 of the 13 values log-spaced from 1e-3 to 0.5 (3 significant digits) and two steps below; I = 0.5 overlaps grains by
    # more than max_overlap_d at this fidelity (2 of 3 seeds) and is run at a quarter of the step in dt_check
    I: [0.000355, 0.000596, 0.001, 0.00168, 0.00282, 0.00473, 0.00794, 0.0133, 0.0224, 0.0375, 0.063, 0.106, 0.177, 0.298]
    seed: [1, 2, 3]
    pressure: 2.0e4    # [Pa]: the mid-depth normal stress of a 24 d layer on the incline
    grains: 400
    block_strain: 1.0
    steady_blocks: 8
    steady_k: 2.0
    steady_tol: 0.05
    min_strain: 2.0
    max_strain: 40.0
  dt_check:
    description: "time-step check: the same cells at a quarter of the fast fidelity's step"
    fidelity: fast_dt10
    I: [0.0375, 0.106, 0.298, 0.5]
    seed: [1, 2, 3]
    pressure: 2.0e4
    grains: 400
  size_check:
    description: "cell-size check: 1600 grains (40 x 40) against the 400 of plane_shear"
    fidelity: fast
    I: [0.0133, 0.106]
    seed: [1, 2, 3]
    pressure: 2.0e4
    grains: 1600
  # Pressure checks (docs/plane_shear.md, "Plane shear against the incline"): the incline's bulk
  # spans P ~ 5-90 kPa (24-48 d layers); mu(I) at the incline's I of the Figure 3 angles, at a
  # quarter and four times the reference's P (stiffness number (E/P)^(2/3) from 1.9e4 to 3.0e3)
  pressure_low:
    description: "pressure check: P = 5 kPa against the 20 kPa of plane_shear"
    fidelity: fast
    I: [0.0375, 0.063]
    seed: [1, 2, 3, 4, 5, 6]
    pressure: 5.0e3
    grains: 400
  pressure_high:
    description: "pressure check: P = 80 kPa against the 20 kPa of plane_shear"
    fidelity: fast
    I: [0.0375, 0.063]
    seed: [1, 2, 3, 4, 5, 6]
    pressure: 8.0e4
    grains: 400
