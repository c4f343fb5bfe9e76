# The full finite-slide sweep of issue 19 (docs/slide.md): every angle from 20 to 35 deg at every
# volume (H = 24 to 135 d at thickness_ratio 0.25: A over 1.5 decades), and a fixed-H check of the
# geometry (H = 56 d at 30 deg, thickness ratios 0.125 and 0.5: the volume at a fixed drop), 3 seeds each.
# config/slide.yaml is the part of it that was run (docs/slide/).
#   .venv/bin/python -m analysis.dem.slide_cost config/slide_full.yaml      (predicted cost per case)
#   snakemake -j2 slide --configfile config/slide_full.yaml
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
    # as config/config.yaml
    E: 1.31e10
    dt_factor: 40
    pair_style: gran/hertz/history
    skin_d: 0.6
    max_overlap_d: 0.05

ranks: 1

slide:
  volume:
    description: "Volume sweep: H = 24 to 135 d at thickness_ratio 0.25 (A over 1.5 decades), 20-35 deg, 3 seeds"
    fidelity: fast
    H_d: [24, 36, 56, 88, 135]
    theta: [20, 25, 30, 35]
    seed: [1, 2, 3]
    thickness_ratio: 0.25
  fixed_H_thin:
    description: "Fixed slope height H = 56 d at 30 deg, a thinner layer (h/H = 0.125)"
    fidelity: fast
    H_d: [56]
    theta: [30]
    seed: [1, 2, 3]
    thickness_ratio: 0.125
  fixed_H_thick:
    description: "Fixed slope height H = 56 d at 30 deg, a thicker layer (h/H = 0.5)"
    fidelity: fast
    H_d: [56]
    theta: [30]
    seed: [1, 2, 3]
    thickness_ratio: 0.5
