"""Restitution e(v) of two equal disks for both damping models; writes bench/results/restitution.csv.

    .venv/bin/python bench/restitution_curve.py            (about 30 s on 2 cores)

Columns: E [Pa], d/d_mean (grain size relative to the damping calibration, d_mean = 0.1 m),
v_impact [m/s], e measured with LAMMPS for damping viscoelastic, Ramírez et al. (1999)
second-order expansion and SciPy integration of the same force law (both with LAMMPS's
m_eff-dependent damping), the expansion for the paper's mass-independent damping, and
e measured with damping coeff_restitution (set value --restitution, default 0.8).
"""
from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.dem.contact import ContactModel  # noqa: E402
from analysis.dem.restitution import C1, C2, ode_restitution, run_two_grain  # noqa: E402

D_MEAN = 0.1
VELOCITIES = [0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0]
MODULI = [1.31e10, 1.31e8]
SIZES = [1.0, 0.8, 1.2]


def paper_brilliantov(c: ContactModel, v: float, d: float) -> float:
    """Expansion with the paper's damping (no m_eff factor): A = A_ref for every pair."""
    x = c.dissipative_time(D_MEAN) * c.hertz_alpha(d) ** 0.4 * v**0.2
    return 1 - C1 * x + C2 * x * x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--restitution", type=float, default=0.8)
    ap.add_argument("--out", type=Path, default=ROOT / "bench/results/restitution.csv")
    args = ap.parse_args()

    rows = []
    for E in MODULI:
        visco = ContactModel(E=E)
        const = ContactModel(E=E, damping="coeff_restitution", restitution=args.restitution)
        for s in SIZES:
            d = s * D_MEAN
            for v in VELOCITIES:
                ev = run_two_grain(visco, v, d=d, d_mean=D_MEAN)["restitution"]
                ec = run_two_grain(const, v, d=d, d_mean=D_MEAN)["restitution"]
                x = visco.dissipative_time(D_MEAN, d) * visco.hertz_alpha(d) ** 0.4 * v**0.2
                rows.append({
                    "E": E, "d_over_dmean": s, "v_impact": v,
                    "e_viscoelastic": ev,
                    "e_brilliantov": 1 - C1 * x + C2 * x * x,
                    "e_ode": ode_restitution(visco, v, d=d, d_mean=D_MEAN),
                    "e_paper_brilliantov": paper_brilliantov(visco, v, d),
                    "e_coeff_restitution": ec,
                })
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})

    print(f"wrote {args.out.relative_to(ROOT)}  ({len(rows)} rows)")
    hdr = f"{'E [Pa]':>9} {'d/dm':>5} {'v [m/s]':>8} {'e_visco':>8} {'brill.':>8} {'ode':>8} {'paper':>8} {'e_const':>8}"
    print(hdr)
    for r in rows:
        print(f"{r['E']:9.3g} {r['d_over_dmean']:5.2f} {r['v_impact']:8.3g} {r['e_viscoelastic']:8.5f} "
              f"{r['e_brilliantov']:8.5f} {r['e_ode']:8.5f} {r['e_paper_brilliantov']:8.5f} "
              f"{r['e_coeff_restitution']:8.5f}")
    dev = max(abs(r["e_viscoelastic"] - r["e_ode"]) for r in rows)
    print(f"max |e_lammps - e_ode| = {dev:.2e}")


if __name__ == "__main__":
    main()
