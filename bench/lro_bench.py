"""Shared machinery of the performance benchmarks (bench/run_tradeoff.py, bench/scaling.py).

One *spec* (a dict) = one numerical setting of one case.  ``run_spec(spec)``
settles the packing (shared by specs that differ only in the flow stage),
runs the flow with the project's own API (``analysis.dem.simulate``), measures the
CPU time of the LAMMPS children (``getrusage(RUSAGE_CHILDREN)``: user+sys,
not disturbed by other people's jobs on the same cores, unlike wall time),
and caches a JSON record (COM series, last velocity profiles, timings,
overlaps) under ``bench/results/runs/``.  A cached record is reused: delete
it to rerun.  Only one LAMMPS process runs at a time (a lock file), so
several bench scripts may be started without competing for a core.

Raw LAMMPS folders go to ``$LRO_BENCH_WORK`` (default ``/tmp/lro_bench``).
"""
from __future__ import annotations

import contextlib
import copy
import fcntl
import hashlib
import json
import os
import resource
import sys
import time
import traceback
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from analysis.dem import decks, stages  # noqa: E402
from analysis.dem.lammps_output import read_ave_chunk, read_ave_time  # noqa: E402
from analysis.dem.launch import LammpsRunError  # noqa: E402
from analysis.scenes import cases_from_config, validate_config  # noqa: E402

RESULTS = ROOT / "bench" / "results"
RUNS = RESULTS / "runs"
WORK = Path(os.environ.get("LRO_BENCH_WORK", "/tmp/lro_bench"))
LOCK = WORK / "lammps.lock"

PAPER_E = 1.31e10

DEFAULT_SPEC = {
    "kind": "accel",          # accel = slope for duration_s; runout = slope to H_com then flat
    "E": PAPER_E,
    "dt_factor": 1.0,
    "skin_d": 0.3,
    "h_d": 24,
    "width_d": 48,
    "theta": 20.0,
    "H_com": None,
    "seed": 1,
    "duration_s": 8.0,
    "flat_max_s": 30.0,
    "com_every_s": 0.05,
    "profiles_every_s": 1.0,
    "dumps_every_s": None,
    "overlap_checks": 20,
    "pair_style": "granular",
    "ranks": 1,
}


def full_spec(spec: dict) -> dict:
    out = copy.deepcopy(DEFAULT_SPEC)
    out.update(spec)
    if out["kind"] == "runout" and out["H_com"] is None:
        out["H_com"] = 1.0
    return out


def _key(d: dict) -> str:
    return hashlib.sha1(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:12]


def packing_key(spec: dict) -> dict:
    """The parameters the settled packing depends on."""
    return {k: spec[k] for k in ("E", "dt_factor", "skin_d", "h_d", "width_d", "seed", "pair_style", "ranks")}


def spec_key(spec: dict) -> str:
    return _key(full_spec(spec))


def make_case(spec: dict):
    """The project's Case for ``spec`` (through validate_config / cases_from_config)."""
    s = full_spec(spec)
    scene = {
        "fidelity": "bench",
        "h_d": [s["h_d"]],
        "theta": [s["theta"]],
        "width_d": [s["width_d"]],
        "seed": [s["seed"]],
        "duration_s": s["duration_s"],
        "outputs": {"com_every_s": s["com_every_s"], "profiles_every_s": s["profiles_every_s"],
                    "dumps_every_s": s["dumps_every_s"], "overlap_checks": s["overlap_checks"]},
    }
    if s["kind"] == "runout":
        scene.update(stages="slope+flat", slope_stop="distance", H_com=[s["H_com"]], flat_max_s=s["flat_max_s"])
    else:
        scene.update(stages="slope", slope_stop="duration")
    config = {
        "fidelities": {"bench": {"E": float(s["E"]), "dt_factor": float(s["dt_factor"]),
                                 "skin_d": float(s["skin_d"]), "max_overlap_d": 0.5}},
        "scenes": {"bench": scene},
    }
    config = validate_config(config)
    (case,) = cases_from_config(config)
    return case


def _set_pair_style(deck_text: str, case, pair_style: str) -> str:
    """Re-render the contact block of a deck with ``pair_style``."""
    if pair_style == "granular":
        return deck_text
    contact = decks.contact_model(case.material, case.numerics["E"])
    default = decks._environment().get_template("contact.lmp").render(contact=contact.lammps_params(case.material["d"]))
    other = decks._environment().get_template("contact.lmp").render(
        contact=contact.lammps_params(case.material["d"], pair_style=pair_style))
    if default not in deck_text:
        raise RuntimeError("contact block not found in the rendered deck")
    return deck_text.replace(default, other)


@contextlib.contextmanager
def lammps_lock():
    WORK.mkdir(parents=True, exist_ok=True)
    with open(LOCK, "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def settle_packing(spec: dict) -> tuple[Path, dict]:
    """Settled packing of ``spec`` (cached in WORK/packings/<key>/)."""
    s = full_spec(spec)
    pk = packing_key(s)
    folder = WORK / "packings" / _key(pk)
    layer_json = folder / "layer.json"
    if layer_json.exists():
        return folder, json.loads(layer_json.read_text())
    folder.mkdir(parents=True, exist_ok=True)
    case = make_case(s)
    info = stages.write_initial_packing(case, folder / "initial.data", folder / "in.settle.lmp")
    deck = folder / "in.settle.lmp"
    deck.write_text(_set_pair_style(deck.read_text(), case, s["pair_style"]))
    c0, w0 = child_cpu(), time.monotonic()
    layer = stages.settle(case, deck, folder / "initial.data", folder / "settled.restart",
                          folder / "settled.dump", folder / "layer.tmp.json", ranks=s["ranks"])
    layer.update(settle_cpu_s=child_cpu() - c0, settle_wall_s=time.monotonic() - w0, packing=pk,
                 n_packing=info["n_flow"] + info["n_base"])
    layer_json.write_text(json.dumps(layer, indent=1, default=float))
    (folder / "layer.tmp.json").unlink()
    return folder, layer


def run_spec(spec: dict, force: bool = False, keep_raw: bool = False) -> dict:
    """Run (or load) the record of ``spec``."""
    s = full_spec(spec)
    key = _key(s)
    record_path = RUNS / f"{key}.json"
    if record_path.exists() and not force:
        return json.loads(record_path.read_text())
    RUNS.mkdir(parents=True, exist_ok=True)
    record = {"key": key, "spec": s, "ok": False}
    with lammps_lock():
        t_start = time.time()
        try:
            folder, layer = settle_packing(s)
            record["settle"] = {k: layer.get(k) for k in ("settle_cpu_s", "settle_wall_s", "loop_s", "steps",
                                                           "n_flow", "n_base", "h", "max_overlap_d")}
            case = make_case(s)
            out = WORK / "runs" / key
            deck = WORK / "runs" / f"{key}.in.flow.lmp"
            deck.parent.mkdir(parents=True, exist_ok=True)
            stages.render_flow(case, folder / "layer.json", deck)
            deck.write_text(_set_pair_style(deck.read_text(), case, s["pair_style"]))
            c0, w0 = child_cpu(), time.monotonic()
            summary = stages.run_flow(case, deck, folder / "settled.restart", out, ranks=s["ranks"])
            flow_cpu = child_cpu() - c0
            record["flow"] = {**summary, "cpu_s": flow_cpu, "wall_outer_s": time.monotonic() - w0}
            com = read_ave_time(out / "com.txt")
            record["com"] = {k: com[k].tolist() for k in ("t", "x_com", "v_com", "ke", "stage")}
            if s["profiles_every_s"] is not None:
                from analysis.post.to_hdf5 import in_situ_profiles

                p = in_situ_profiles(case, out, folder / "layer.json")
                record["profiles"] = {"y": p["y"].tolist(), "time": p["time"].tolist(), "vx": p["vx"].tolist()}
            if s["dumps_every_s"] is not None:
                record["dump_analysis"] = _time_dump_analysis(case, out, folder / "layer.json")
            record["ok"] = True
            if not keep_raw:
                import shutil

                for name in ("overlap.dump", "dump.lammpstrj", "profiles.txt"):
                    with contextlib.suppress(FileNotFoundError):
                        (out / name).unlink()
                shutil.rmtree(out / "nothing", ignore_errors=True)
        except LammpsRunError as err:
            record["error"] = str(err)
        except Exception as err:  # noqa: BLE001  (record and go on with the next spec)
            record["error"] = f"{type(err).__name__}: {err}\n{traceback.format_exc()}"
        record["finished"] = time.strftime("%Y-%m-%d %H:%M:%S")
        record["elapsed_s"] = time.time() - t_start
    record_path.write_text(json.dumps(record, default=float))
    return record


def _time_dump_analysis(case, out: Path, layer_json: Path) -> dict:
    """Time the dump + MDAnalysis route to the depth profiles (vs the in-situ one)."""
    from analysis.post.to_hdf5 import dump_depth_profiles

    t0, c0 = time.monotonic(), time.process_time()
    dump_depth_profiles(case, out, layer_json, out / "profiles_dump.h5")
    size = (out / "dump.lammpstrj").stat().st_size
    return {"wall_s": time.monotonic() - t0, "cpu_s": time.process_time() - c0, "dump_bytes": size}


def total_cpu(record: dict) -> float:
    """CPU seconds of a case: settling + flow (LAMMPS children, user+sys)."""
    return float(record["settle"]["settle_cpu_s"]) + float(record["flow"]["cpu_s"])


def log(msg: str) -> None:
    print(time.strftime("%H:%M:%S"), msg, flush=True)


def vcom_on_grid(record: dict, t_grid: np.ndarray) -> np.ndarray:
    t = np.asarray(record["com"]["t"])
    v = np.asarray(record["com"]["v_com"])
    return np.interp(t_grid, np.concatenate([[0.0], t]), np.concatenate([[0.0], v]))
