# The finite slide at the paper's own numerics (issue 19 item 6, docs/slide.md "Fidelity"): the
# smallest slide of config/slide_full.yaml (H = 24 d at 30 deg, thickness_ratio 0.25; scene
# `volume`, fast: E as the paper, 40x its time step, gran/hertz/history) beside the same slides at
# the paper's numerics (dt_factor 1, pair_style granular), same seeds, 6 of them (three more than
# the sweep's, for the resolution of the paired difference): the same lattice and diameters
# (analysis.dem.slide.slope_packing is deterministic in the seed), each settled in its own deck at
# its own step; paired by seed (analysis.science.slide_fidelity.fidelity_comparison).
#   snakemake -j2 slide --configfile config/slide_exact.yaml
#   mkdir -p docs/slide/exact && cp results/slide_summary/* docs/slide/exact/
# The `volume` cases of seeds 1-3 are config/slide_full.yaml's (same settings: a run of that config is reused).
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
    # as config/slide_full.yaml
    E: 1.31e10
    dt_factor: 40
    pair_style: gran/hertz/history
    skin_d: 0.6
    max_overlap_d: 0.05
  exact:
    # the paper's numerics (section 2.1), as config/exact_numerics.yaml
    E: 1.31e10
    dt_factor: 1
    pair_style: granular
    skin_d: 0.3
    max_overlap_d: 0.05

ranks: 1

slide:
  volume:
    description: "Volume sweep: H = 24 to 135 d at thickness_ratio 0.25 (A over 1.5 decades), 20-35 deg, 3 seeds"
    fidelity: fast
    H_d: [24]
    theta: [30]
    seed: [1, 2, 3, 4, 5, 6]
    thickness_ratio: 0.25
  volume_exact:
    description: "The H = 24 d, 30 deg slides of scene volume at the paper's numerics (dt_factor 1, pair granular), seeds 1-6"
    fidelity: exact
    H_d: [24]
    theta: [30]
    seed: [1, 2, 3, 4, 5, 6]
    thickness_ratio: 0.25
