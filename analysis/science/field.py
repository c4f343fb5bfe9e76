"""Field-data comparison of the runout law (Parez & Aharonov 2015, Sec. 3.2, Eqs. 22-24).

Reads a table of observed rock avalanches (fall height H, runout L, volume V) and
compares three runout predictions with the observations:

* ``eq24``        L = H / mu0 + R_f(V), Eq. 24 (``theory.runout``; R_f from Eq. 22);
* ``rigid_block`` L = H / mu0, the first term of Eq. 24 alone (a rigid block with friction mu0);
* ``scheidegger`` Scheidegger (1973) volume regression log10(H/L) = 0.62419 - 0.15666 log10 V
  (V in m^3), i.e. L = H / 10**(0.62419 - 0.15666 log10 V).

The shipped table is ``data/field/canadian_rock_avalanches.csv`` (Mitchell, McDougall et
al., Landslides 2020; PRE-RA repository, GPL-3.0; see ``data/field/SOURCE.md``).
Lengths in m, volumes in m^3, angles in degrees.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, NamedTuple, Sequence

import numpy as np

import theory

#: Eq. 24 parameters used by the paper for Figures 6-7.
DEFAULT_MU0 = 0.55
DEFAULT_ALPHA_THR = 1.5  # degrees (Campbell et al.)

#: Scheidegger (1973): log10(H/L) = A + B log10(V / m^3).
SCHEIDEGGER_A = 0.62419
SCHEIDEGGER_B = -0.15666

#: Column names in the field table and the factor turning ``Volume`` into m^3.
NAME_COLUMN, H_COLUMN, L_COLUMN, V_COLUMN = "Event Name", "H", "L", "Volume"
VOLUME_UNIT_M3 = 1.0e6  # the table's Volume is in million m^3

MODELS = ("eq24", "rigid_block", "scheidegger")
MODEL_LABELS = {
    "eq24": "Eq. 24: H/mu0 + R_f(V)",
    "rigid_block": "Rigid block: H/mu0",
    "scheidegger": "Scheidegger (1973): log10(H/L) = 0.62419 - 0.15666 log10 V",
}

FIELD_CITATION = (
    "Field data: 49 Canadian rock avalanches of Mitchell, McDougall et al., \"Rock avalanche "
    "runout prediction using stochastic analysis of a regional dataset\", Landslides (2020); "
    "file Can_data.csv of the PRE-RA repository (admitchell/PRE-RA, commit e17dafe, GPL-3.0)."
)


@dataclass(frozen=True)
class FieldTable:
    """Observed landslides: ``name`` (str), ``H`` and ``L`` [m], ``V`` [m^3], one entry each."""

    name: tuple[str, ...]
    H: np.ndarray
    L: np.ndarray
    V: np.ndarray
    source: str = ""

    def __len__(self) -> int:
        return len(self.name)

    @property
    def heim_ratio(self) -> np.ndarray:
        """Observed Heim's ratio H / L."""
        return self.H / self.L


def _number(text: str, column: str, row: int, path) -> float:
    try:
        x = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{path}: row {row}, column {column!r}: not a number: {text!r}") from None
    if not math.isfinite(x) or x <= 0:
        raise ValueError(f"{path}: row {row}, column {column!r}: must be a finite number > 0, got {text!r}")
    return x


def read_field_table(path, encoding: str = "latin-1", volume_unit_m3: float = VOLUME_UNIT_M3) -> FieldTable:
    """Read a field table with columns ``Event Name``, ``H`` [m], ``L`` [m], ``Volume``.

    ``Volume`` is multiplied by ``volume_unit_m3`` (default 1e6: the shipped table gives
    million m^3).  The file is decoded as latin-1 by default (the shipped table holds 0xA0
    bytes); names are stripped of surrounding (also no-break) spaces.  Other columns are
    ignored.  Raises ``ValueError`` on a missing column, an empty table, or a value that is
    not a finite positive number (naming file, row and column); ``FileNotFoundError`` if
    the file does not exist.
    """
    path = Path(path)
    text = path.read_bytes().decode(encoding)
    reader = csv.DictReader(io.StringIO(text, newline=""))
    header = [h.strip() for h in (reader.fieldnames or [])]
    missing = [c for c in (NAME_COLUMN, H_COLUMN, L_COLUMN, V_COLUMN) if c not in header]
    if missing:
        raise ValueError(f"{path}: missing column(s) {missing}; found {header}")
    reader.fieldnames = header
    names, H, L, V = [], [], [], []
    for i, rec in enumerate(reader, start=2):  # row 1 is the header
        if not any((v or "").strip() for v in rec.values() if isinstance(v, str)):
            continue  # blank line
        name = (rec[NAME_COLUMN] or "").strip()
        if not name:
            raise ValueError(f"{path}: row {i}: empty {NAME_COLUMN!r}")
        names.append(name)
        H.append(_number(rec[H_COLUMN], H_COLUMN, i, path))
        L.append(_number(rec[L_COLUMN], L_COLUMN, i, path))
        V.append(_number(rec[V_COLUMN], V_COLUMN, i, path) * volume_unit_m3)
    if not names:
        raise ValueError(f"{path}: no data rows")
    return FieldTable(tuple(names), np.array(H), np.array(L), np.array(V), source=str(path))


# ---------------------------------------------------------------- runout models

def eq24_runout(H, V, mu0=DEFAULT_MU0, alpha_thr=DEFAULT_ALPHA_THR) -> np.ndarray:
    """Eq. 24: L = H/mu0 + (3V / (pi tan alpha_thr))^{1/3} [m] (``theory.runout``)."""
    return np.asarray(theory.runout(H, V, mu0=mu0, alpha_thr=alpha_thr).L, dtype=float)


def rigid_block_runout(H, mu0=DEFAULT_MU0) -> np.ndarray:
    """The first term of Eq. 24 alone: L = H / mu0 [m]."""
    H = np.asarray(H, dtype=float)
    if not np.all(np.isfinite(H)) or np.any(H <= 0):
        raise ValueError("H must be finite and > 0")
    if not (math.isfinite(mu0) and mu0 > 0):
        raise ValueError(f"mu0 must be finite and > 0, got {mu0!r}")
    return H / mu0


def scheidegger_heim_ratio(V) -> np.ndarray:
    """Scheidegger (1973): H/L = 10**(0.62419 - 0.15666 log10 V), V [m^3]."""
    V = np.asarray(V, dtype=float)
    if not np.all(np.isfinite(V)) or np.any(V <= 0):
        raise ValueError("V must be finite and > 0 [m^3]")
    return 10.0 ** (SCHEIDEGGER_A + SCHEIDEGGER_B * np.log10(V))


def scheidegger_runout(H, V) -> np.ndarray:
    """Scheidegger (1973) runout L = H / (H/L)(V) [m]; H [m], V [m^3]."""
    H = np.asarray(H, dtype=float)
    if not np.all(np.isfinite(H)) or np.any(H <= 0):
        raise ValueError("H must be finite and > 0")
    return H / scheidegger_heim_ratio(V)


def predict_runouts(H, V, mu0=DEFAULT_MU0, alpha_thr=DEFAULT_ALPHA_THR) -> dict[str, np.ndarray]:
    """Runout L [m] of each model in ``MODELS`` for observed H [m] and V [m^3]."""
    return {
        "eq24": eq24_runout(H, V, mu0, alpha_thr),
        "rigid_block": rigid_block_runout(H, mu0),
        "scheidegger": scheidegger_runout(H, V),
    }


# ---------------------------------------------------------------- error measures

class ModelErrors(NamedTuple):
    """``median_ratio`` = median(L_pred / L_obs); ``rms_log10`` = sqrt(mean(log10(L_pred/L_obs)^2))."""

    median_ratio: float
    rms_log10: float
    n: int


def model_errors(L_obs, L_pred) -> ModelErrors:
    """Median predicted/observed ratio and root-mean-square log10 error of L_pred vs L_obs.

    Both arrays must have the same shape, at least one element, and be finite and > 0.
    (In log space the errors of Heim's ratio H/L are the same numbers, with the ratio inverted.)
    """
    obs = np.asarray(L_obs, dtype=float)
    pred = np.asarray(L_pred, dtype=float)
    if obs.shape != pred.shape:
        raise ValueError(f"L_obs and L_pred differ in shape: {obs.shape} vs {pred.shape}")
    if obs.size == 0:
        raise ValueError("L_obs and L_pred are empty")
    for name, a in (("L_obs", obs), ("L_pred", pred)):
        if not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise ValueError(f"{name} must be finite and > 0")
    ratio = pred / obs
    return ModelErrors(float(np.median(ratio)), float(np.sqrt(np.mean(np.log10(ratio) ** 2))), int(obs.size))


class ErrorRow(NamedTuple):
    model: str
    description: str
    n: int
    median_ratio: float
    rms_log10: float


def error_table(L_obs, predictions: Mapping[str, Sequence[float]], labels: Mapping[str, str] | None = None) -> list[ErrorRow]:
    """One ``ErrorRow`` per model in ``predictions`` (model name -> predicted L), in its order."""
    labels = {**MODEL_LABELS, **(labels or {})}
    rows = []
    for model, L_pred in predictions.items():
        e = model_errors(L_obs, L_pred)
        rows.append(ErrorRow(model, labels.get(model, model), e.n, e.median_ratio, e.rms_log10))
    return rows


def field_error_table(table: FieldTable, mu0=DEFAULT_MU0, alpha_thr=DEFAULT_ALPHA_THR) -> list[ErrorRow]:
    """The error table of the three models for a ``FieldTable``."""
    return error_table(table.L, predict_runouts(table.H, table.V, mu0, alpha_thr))


CSV_COLUMNS = ("model", "description", "n", "median_ratio", "rms_log10")


def write_error_table_csv(rows: Sequence[ErrorRow], path) -> Path:
    """CSV with columns model, description, n, median_ratio (L_pred/L_obs), rms_log10."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([r.model, r.description, r.n, f"{r.median_ratio:.4f}", f"{r.rms_log10:.4f}"])
    return path


def error_table_markdown(rows: Sequence[ErrorRow], mu0=DEFAULT_MU0, alpha_thr=DEFAULT_ALPHA_THR,
                         citation: str = FIELD_CITATION) -> str:
    """The error table as GitHub Markdown, with the parameters and the data citation below it."""
    lines = [
        "| Model | n | Median L_pred/L_obs | RMS log10 error |",
        "|---|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(f"| {r.description} | {r.n} | {r.median_ratio:.2f} | {r.rms_log10:.3f} |")
    lines += [
        "",
        f"mu0 = {mu0:g}, alpha_thr = {alpha_thr:g} deg; V in m^3. RMS log10 error = "
        "sqrt(mean(log10(L_pred/L_obs)^2)) (0.301 = a factor of 2).",
        "",
        citation,
    ]
    return "\n".join(lines) + "\n"


def write_error_table_markdown(rows: Sequence[ErrorRow], path, mu0=DEFAULT_MU0, alpha_thr=DEFAULT_ALPHA_THR) -> Path:
    """Write ``error_table_markdown`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(error_table_markdown(rows, mu0, alpha_thr), encoding="utf-8")
    return path
