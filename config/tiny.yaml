# The tiny scene: a few hundred soft grains, seconds of CPU.  Used by the tests
# and CI; run it with:  snakemake -j2 --configfile config/tiny.yaml
fidelities:
  tiny:
    E: 1.31e+9         # 10x softer than the paper
    dt_factor: 10      # 10x the paper's step, still ~1/3 of the Rayleigh step
    max_overlap_d: 0.05
scenes:
  tiny:
    description: "12 d thick, 16 d wide layer down a 24 deg slope, then on the flat plane"
    fidelity: tiny
    stages: slope+flat
    slope_stop: distance
    h_d: [12]
    theta: [24]
    H_com: [0.5]
    width_d: [16]
    seed: [1]
    duration_s: 10
    flat_max_s: 10
    v_stop: 0.005
    outputs:
      com_every_s: 0.02
      profiles_every_s: 0.1
      dumps_every_s: 0.1
      overlap_checks: 10
