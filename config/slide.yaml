# Finite slides (issue 19 item 2, docs/slide.md): a layer covering a glued slope from its top at
# height H down to the valley (the paper's Figure 1), released, run until at rest.
#   snakemake -j1 slide --configfile config/slide.yaml
# The volume sweep at a fixed geometry: thickness_ratio h/H = 0.25, so the cross-section area is
# A = 0.25 H^2 / sin(theta) and H / A^(1/2) = 2 sin(theta)^(1/2) (1.41 at 30 deg; the paper's field
# relation H = 1.5 V^(1/3) is the 3-D counterpart).  H_d from 24 to 135 d: A over 1.5 decades.
# Scenes fixed_H_thin/thick: the volume at a fixed drop (H = 56 d, h/H = 0.125 and 0.5).
# The full sweep of the issue (four angles at every volume, three seeds each) is config/slide_full.yaml.
# Same grains, contact law and fast fidelity as the default config.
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
    description: "Volume sweep at 30 deg: H = 24 to 88 d at thickness_ratio 0.25, 3 seeds"
    fidelity: fast
    H_d: [24, 36, 56, 88]
    theta: [30]
    seed: [1, 2, 3]
    thickness_ratio: 0.25
  volume_large:
    description: "The largest volume of the sweep at 30 deg: H = 135 d (A 1.5 decades above H = 24 d), 3 seeds"
    fidelity: fast
    H_d: [135]
    theta: [30]
    seed: [1, 2, 3]
    thickness_ratio: 0.25
  angle:
    description: "Slope angle at the three smallest volumes: 20, 25 and 35 deg, 3 seeds"
    fidelity: fast
    H_d: [24, 36, 56]
    theta: [20, 25, 35]
    seed: [1, 2, 3]
    thickness_ratio: 0.25
  fixed_H_thin:
    description: "Fixed slope height H = 56 d at 30 deg, a thinner layer (h/H = 0.125): the volume at a fixed drop"
    fidelity: fast
    H_d: [56]
    theta: [30]
    seed: [1, 2, 3]
    thickness_ratio: 0.125
  fixed_H_thick:
    description: "Fixed slope height H = 56 d at 30 deg, a thicker layer (h/H = 0.5): the volume at a fixed drop"
    fidelity: fast
    H_d: [56]
    theta: [30]
    seed: [1, 2, 3]
    thickness_ratio: 0.5
  angle_large:
    description: "Slope angle at H = 88 d: 20, 25 and 35 deg, 3 seeds (the angle sweep over one decade of area)"
    fidelity: fast
    H_d: [88]
    theta: [20, 25, 35]
    seed: [1, 2, 3]
    thickness_ratio: 0.25
