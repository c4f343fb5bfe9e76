# Flow thresholds h_stop(theta), h_start(theta) and Pouliquen's flow rule (issue 18 item 3,
# docs/threshold.md).  `snakemake -j1 threshold_docs --configfile config/threshold.yaml`
# Same grains, contact law, glued base and fast fidelity as the default config; 48 d wide layers.
material:
  d: 0.1               # mean grain diameter [m]
  poisson: 0.235
  rho_p: 2500.0        # [kg/m^3]
  mu_gg: 0.5           # grain-grain friction
  damping: viscoelastic
  gamma: 0.8           # paper's normal damping, in units of d*sqrt(rho_p*E)
  g: 9.81

fidelities:
  fast:                # as config/config.yaml's fast
    E: 1.31e10
    dt_factor: 40
    pair_style: gran/hertz/history
    skin_d: 0.6
    max_overlap_d: 0.05

ranks: 1

threshold:
  h_stop:
    description: "h_stop: layers flowing at 26 deg for 30 sqrt(h/g), then turned to theta; stop = rms v_COM < 0.005 sqrt(g d) over 10 sqrt(h/g) within 150 sqrt(h/g)"
    protocol: stop
    fidelity: fast
    theta_prep: 26
    prep_tau: 30
    # thin layers decelerate slowly (a 2 d layer at 17.5 deg still moved after 100 sqrt(h/g)): a long bound
    t_max_tau: 150
    window_tau: 10
    # thicknesses bracketing the threshold of one-seed trial runs at each angle; the window of
    # angles in which h_stop is between 2 and 13 d is narrow for these grains (16.5-17.5 deg)
    grid:
      - {theta: 16.5, h_d: [6, 8, 10]}
      - {theta: 16.75, h_d: [5, 7, 9]}
      - {theta: 17, h_d: [3, 5, 7]}
      - {theta: 17.25, h_d: [2, 3.5, 5]}
      - {theta: 17.5, h_d: [2, 3, 4]}
    seed: [1, 2, 3, 4, 5]
    # 32 d: at least 3 times the thickest layer (10 d); the flows that run to t_max dominate the cost,
    # which is proportional to the width
    width_d: 32
  h_start:
    description: "h_start: settled layers tilted from rest to theta; flows = v_COM > 0.1 sqrt(g d) between 10 and 50 sqrt(h/g)"
    protocol: start
    fidelity: fast
    t_max_tau: 50
    onset_min_tau: 10
    # thicknesses bracketing the outcomes of one-seed trial runs at each angle
    grid:
      - {theta: 17, h_d: [9, 12, 15]}
      - {theta: 18, h_d: [6, 8, 10]}
      - {theta: 19, h_d: [5, 7, 9]}
      - {theta: 20, h_d: [2.5, 4, 6]}
      - {theta: 21, h_d: [2, 3, 4.5]}
    seed: [1, 2, 3, 4, 5]
    width_d: 48
