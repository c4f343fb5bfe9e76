# The collapse at the paper's own numerics (issue 19 item 6, docs/spreading.md "Fidelity"): the
# a = 1, 20 d columns of config/collapse.yaml's scene `column` (fast: E as the paper, 40x its time
# step, gran/hertz/history) beside the same columns at the paper's numerics (dt_factor 1,
# pair_style granular: hertz/material + mindlin), same seeds (6: 3 pairs resolved nothing but the
# largest overlap), so the same initial lattice and
# diameters (analysis.dem.collapse.column_packing is deterministic in the seed); paired by seed in
# summary.md's fidelity line and fidelity.{csv,md} (analysis.science.spreading.fidelity_comparison).
#   snakemake -j2 spreading --configfile config/collapse_exact.yaml
#   mkdir -p docs/spreading/exact && cp results/spreading/* docs/spreading/exact/
# About 40x the fast CPU per case (docs/spreading/exact/cases.csv: loop_s).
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
    # as config/collapse.yaml
    E: 1.31e10
    dt_factor: 40
    pair_style: gran/hertz/history
    max_overlap_d: 0.05
  exact:
    # the paper's numerics (section 2.1), as config/exact_numerics.yaml
    E: 1.31e10
    dt_factor: 1
    pair_style: granular
    skin_d: 0.3
    max_overlap_d: 0.05

ranks: 1
allow_unstable: true

collapse:
  column:
    description: "Runout, final height and foot angle of the a = 1, 20 d columns (as config/collapse.yaml; seeds 4-6 beyond its 3), 6 seeds"
    fidelity: fast
    L_i_d: [20]
    aspect: [1]
    seed: [1, 2, 3, 4, 5, 6]
    collapse_max_s: 40
  column_exact:
    description: "The same columns at the paper's numerics (dt_factor 1, pair granular), the same 6 seeds"
    fidelity: exact
    L_i_d: [20]
    aspect: [1]
    seed: [1, 2, 3, 4, 5, 6]
    collapse_max_s: 40
