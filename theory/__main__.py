"""Command line interface: ``python -m theory runout --H 100 --V 1e6`` and
``python -m theory vmax --H 100 --theta 35`` (``--json`` for machine-readable output).
"""
from __future__ import annotations

import argparse
import json
import sys

from .runout import max_com_velocity, runout


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m theory", description="Parez & Aharonov (2015) landslide model")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("runout", help="total runout L = H/mu0 + R_f (Eq. 24), Heim's ratio, spread R_f (Eq. 22)")
    r.add_argument("--H", type=float, required=True, help="drop height H [m]")
    r.add_argument("--V", type=float, required=True, help="landslide volume V [m^3]")
    r.add_argument("--mu0", type=float, default=0.55, help="friction coefficient mu0 (default 0.55)")
    r.add_argument("--alpha-thr", type=float, default=1.5, help="deposit foot angle alpha_thr [deg] (default 1.5)")
    r.add_argument("--json", action="store_true", help="print JSON")
    v = sub.add_parser("vmax", help="maximum COM velocity without friction weakening (Eq. 25)")
    v.add_argument("--H", type=float, required=True, help="COM drop height H_COM [m]")
    v.add_argument("--theta", type=float, required=True, help="slope angle theta [deg]")
    v.add_argument("--mu0", type=float, default=0.55, help="friction coefficient mu0 (default 0.55)")
    v.add_argument("--g", type=float, default=9.81, help="gravity g [m/s^2] (default 9.81)")
    v.add_argument("--approximation", choices=("one_mode", "plug"), default="one_mode",
                   help="prefactor: one_mode = the paper's 1.25 (default), "
                        "plug = sqrt(2), the full series' t_s << T limit")
    v.add_argument("--json", action="store_true", help="print JSON")
    return p


def main(argv=None) -> int:
    p = _parser()
    a = p.parse_args(argv)
    try:
        if a.cmd == "runout":
            res = runout(a.H, a.V, mu0=a.mu0, alpha_thr=a.alpha_thr)
            out = {"H_m": a.H, "V_m3": a.V, "mu0": a.mu0, "alpha_thr_deg": a.alpha_thr,
                   "L_m": res.L, "H_over_L": res.heim_ratio, "R_f_m": res.R_f}
            text = (f"runout L   = {res.L:.1f} m   (H/mu0 = {a.H / a.mu0:.1f} m + R_f)\n"
                    f"Heim H/L   = {res.heim_ratio:.3f}\n"
                    f"spread R_f = {res.R_f:.1f} m   (alpha_thr = {a.alpha_thr:g} deg)")
        else:
            vm = max_com_velocity(a.H, a.theta, mu0=a.mu0, g=a.g, approximation=a.approximation)
            out = {"H_m": a.H, "theta_deg": a.theta, "mu0": a.mu0, "g_m_s2": a.g,
                   "approximation": a.approximation, "v_max_m_s": vm}
            text = f"v_max = {vm:.2f} m/s  ({vm * 3.6:.1f} km/h) for H = {a.H:g} m, theta = {a.theta:g} deg, mu0 = {a.mu0:g}"
    except ValueError as exc:
        p.exit(2, f"{p.prog}: error: {exc}\n")
    print(json.dumps(out) if a.json else text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
