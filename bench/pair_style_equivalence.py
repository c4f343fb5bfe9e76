"""Does ``pair_style gran/hertz/history`` reproduce the ``granular`` contact of the paper?

    .venv/bin/python bench/pair_style_equivalence.py [--steps 3000] [--repeats 3]

Mapping (analysis.dem.contact docstring, from PairGranHertzHistory::compute):
F_n = a (Kn δ - m_eff γ_n δ'), F_t = -a (Kt Δs + m_eff γ_t v_t), a = sqrt(δ R_eff), so
Kn = 4/3 E_eff, Kt = k_t (paper), γ_n = η_n0 (viscoelastic), γ_t = 0, xmu = μ_gg, dampflag 0.

1. Two-grain collisions (lammps_inputs/in.two_grain.lmp) with both styles: head-on e(v),
   and oblique hits (v_t = v_n, sticking and sliding) -> v_t after and spin.
2. A layer of ~1000 polydisperse disks (uniform 0.8-1.2 d, rows staggered) on a frozen bumpy base is settled under
   gravity with ``granular`` once, written with write_data, then run for --steps steps with each
   style from the same data file (serial lmp); wall time = "Loop time", median of --repeats.
   Final positions of the two styles are compared.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.dem.contact import ContactModel  # noqa: E402
from analysis.dem.lammps_runtime import lmp_executable  # noqa: E402
from analysis.dem.restitution import run_two_grain, template_environment  # noqa: E402

D = 0.1
STYLES = ("granular", "gran/hertz/history")

LAYER = r"""# Layer of polydisperse unit-depth disks on a frozen bumpy base (bench deck)
units           si
dimension       2
atom_style      sphere
boundary        p f p
comm_modify     vel yes
{% if read_data %}
read_data       {{ read_data }}
{% else %}
# {{ ncol }} x {{ nrow }} sites 1.2 d apart, diameters uniform in 0.8-1.2 d,
# on a base row of touching 1.2 d disks
region          box block 0 {{ 1.2*ncol*d }} {{ -0.6*d }} {{ 1.2*(nrow+3)*d }} {{ -0.5*d }} {{ 0.5*d }}
create_box      1 box
lattice         sq {{ 1.2*d }} origin 0.5 0.0 0.0
region          base block INF INF INF {{ 0.1*d }} INF INF units box
region          bulk block INF INF {{ 0.9*d }} {{ 1.2*(nrow+0.5)*d }} INF INF units box
create_atoms    1 region base
create_atoms    1 region bulk
variable        dia atom {{ 0.8*d }}+{{ 0.4*d }}*random(0,1,{{ seed }})
set             region bulk diameter v_dia
set             region base diameter {{ 1.2*d }}
set             atom * density/disc {{ rho_p }}
# shift every other row by half a site so grains land in pockets (oblique contacts)
group           bulk0 region bulk
variable        shift atom {{ 0.6*d }}*(floor(y/{{ 1.2*d }}+0.5)%2)
displace_atoms  bulk0 move v_shift 0 0 units box
{% endif %}
# base = the row of disks centred at y = 0 (identified by height after read_data too)
variable        ybase atom y<{{ 0.1*d }}
group           base variable ybase
group           mobile subtract all base

{% include "contact.lmp" %}

neighbor        {{ 0.2*d }} bin
neigh_modify    delay 0 every 1 check yes

# the base does not move: no integration, no forces kept
fix             integrate mobile nve/sphere disc
fix             plane all enforce2d
fix             grav mobile gravity 9.81 vector 0 -1 0
timestep        {{ dt }}
compute         ke mobile ke
thermo          {{ steps // 5 }}
thermo_style    custom step atoms c_ke
run             {{ steps }}
{% if write_data %}
write_data      {{ write_data }} nocoeff
{% else %}
write_dump      all custom final.txt id x y vx vy omegaz modify sort id format float %.16g
{% endif %}
"""


def machine() -> str:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"nproc={os.cpu_count()}, CPU: {cpu}, {platform.system()} {platform.release()}"


def run_lmp(deck: str, cwd: Path) -> str:
    (cwd / "in.lmp").write_text(deck)
    p = subprocess.run([lmp_executable(), "-in", "in.lmp", "-nocite", "-log", "log.lammps"],
                       cwd=cwd, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    if p.returncode:
        raise RuntimeError(p.stdout[-3000:] + p.stderr[-2000:])
    return p.stdout


def collisions() -> None:
    c = ContactModel()
    print("1. two-grain collisions, d = 0.1 m, paper step, E = 1.31e10 Pa")
    print(f"{'v_n':>6} {'v_t':>6} {'e granular':>12} {'e classic':>12} {'|de|':>9} "
          f"{'vt_after g':>11} {'vt_after c':>11} {'w g':>9} {'w c':>9}")
    worst = 0.0
    for vn, vt in [(0.01, 0), (0.1, 0), (1.0, 0), (10.0, 0), (1.0, 0.2), (1.0, 1.0), (1.0, 3.0)]:
        g = run_two_grain(c, vn, d=D, v_tangential=vt, pair_style="granular")
        k = run_two_grain(c, vn, d=D, v_tangential=vt, pair_style="gran/hertz/history")
        de = abs(g["restitution"] - k["restitution"])
        worst = max(worst, de, abs(g["vt_after"] - k["vt_after"]))
        print(f"{vn:6.2f} {vt:6.2f} {g['restitution']:12.8f} {k['restitution']:12.8f} {de:9.1e} "
              f"{g['vt_after']:11.6f} {k['vt_after']:11.6f} {g['omega_mean']:9.4f} {k['omega_mean']:9.4f}")
    print(f"   largest difference (e or v_t after) = {worst:.1e}")


def layer(steps: int, repeats: int, settle: int) -> None:
    c = ContactModel()
    env = template_environment()
    tmpl = env.from_string(LAYER)
    common = dict(d=D, rho_p=c.rho_p, dt=c.paper_time_step(D), seed=4321, ncol=40, nrow=24)
    with tempfile.TemporaryDirectory(prefix="pair_equiv_") as tmp:
        tmp = Path(tmp)
        out = run_lmp(tmpl.render(read_data=None, write_data="settled.data", steps=settle,
                                  contact=c.lammps_params(D), **common), tmp)
        natoms = re.search(r"^\s*(\d+) atoms", (tmp / "settled.data").read_text(), re.M).group(1)
        ke = re.findall(r"^\s*\d+\s+\d+\s+(\S+)\s*$", out, re.M)
        ke_hist = ", ".join(f"{float(x):.3g}" for x in ke)
        print(f"\n2. layer: {natoms} disks (incl. 40 base), settled {settle} steps with granular "
              f"(KE every {settle // 5} steps: {ke_hist} J), then {steps} steps per run, serial")
        times, finals = {}, {}
        for rep in range(repeats):
            for style in STYLES:            # interleave styles to share machine noise
                run_dir = tmp / f"{style.replace('/', '_')}_{rep}"
                run_dir.mkdir()
                out = run_lmp(tmpl.render(read_data="../settled.data", write_data=None, steps=steps,
                                          contact=c.lammps_params(D, pair_style=style), **common),
                              run_dir)
                t = float(re.search(r"Loop time of (\S+) on", out).group(1))
                times.setdefault(style, []).append(t)
                finals[style] = np.loadtxt(run_dir / "final.txt", skiprows=9)
        for style in STYLES:
            ts = times[style]
            print(f"   {style:20s} loop times {', '.join(f'{t:.2f}' for t in ts)} s -> median "
                  f"{statistics.median(ts):.2f} s ({statistics.median(ts) / steps / int(natoms) * 1e6:.3f} us/atom-step)")
        ratio = statistics.median(times["granular"]) / statistics.median(times["gran/hertz/history"])
        print(f"   speed ratio granular / gran/hertz/history (wall time) = {ratio:.2f}")
        g, k = finals["granular"], finals["gran/hertz/history"]
        dx = np.hypot(g[:, 1] - k[:, 1], g[:, 2] - k[:, 2])
        dv = np.hypot(g[:, 3] - k[:, 3], g[:, 4] - k[:, 4])
        dw = np.abs(g[:, 5] - k[:, 5])
        vscale = np.hypot(g[:, 3], g[:, 4]).max()
        print(f"   final state, granular vs classic: max |dx| = {dx.max():.2e} m "
              f"({dx.max() / D:.1e} d), max |dv| = {dv.max():.2e} m/s (max |v| {vscale:.2e} m/s), "
              f"max |d omega| = {dw.max():.2e} 1/s (max |omega| {np.abs(g[:, 5]).max():.2e} 1/s)")
    print(f"   machine: {machine()}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--settle", type=int, default=150000)
    args = ap.parse_args()
    collisions()
    layer(args.steps, args.repeats, args.settle)


if __name__ == "__main__":
    main()
