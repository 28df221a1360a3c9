"""The native (non-FMI) closed loop of the core library, beside the FMU co-simulation.

``cargo run --release -p eha-lab --bin eha-closed-loop -- --rate R --cases 1,2 --out DIR --series`` runs
every controller × case × load model × preset in Rust (the same plant and controllers, without the
FMI layer) and writes ``results.csv`` (metrics, printed to a fixed number of decimals) and one
``series_*.csv`` per run (every signal at 1 kHz, printed exactly: Rust's shortest round-trip
format).

Two comparisons, both per run:

* metrics: every FMU metric against the native table within the table's printed precision (half a
  unit of its last printed digit) plus 1e-9 relative;
* trajectories: at the native series' instants (every 1 ms) the FMU record's y, u, d, d̂ and pL
  against the native ones; the discrepancy is max|Δ| over the run divided by max|signal|, per
  signal, and the worst of them is reported. Tolerance 1e-9.

Why these tolerances: both loops run the same Rust plant and controller code with the same
sampling convention (sample at t_k = k·h, hold u over [t_k, t_k + h], the same sub-stepping inside
the plant) and the same demand values (see :class:`demands.SineCase`); doubles cross the FMI
boundary unchanged. The two computations are therefore the same floating-point sequence and
should agree to round-off (in practice bit for bit); 1e-9 leaves room for round-off amplified by
the loop over 10⁵ steps, while any real difference — a one-sample delay, a swapped or mis-scaled
signal, a different parameter default — shows up at 1e-3 or more.
"""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .cosim import COL

PACKAGE = "eha-lab"  #: the workspace crate of the lab (tests/lab), which holds the binary.
BIN = "eha-closed-loop"
TRAJ_TOL = 1e-9
METRIC_REL_TOL = 1e-9

#: Native results.csv header → our metric keys.
NATIVE_METRIC = {
    "max|e|_mm": "max_e_mm",
    "rms_e_mm": "rms_e_mm",
    "max|u|_V": "max_u_V",
    "sat_%": "sat_pct",
    "max|d|_m/s2": "max_d",
    "rms(dhat-d)_m/s2": "rms_obs",
    "max|pL|_bar": "max_pL_bar",
    "u_hf_rms_V": "u_hf_rms_V",
    "u_hf_pp_V": "u_hf_pp_V",
}
#: The native column of the voltage the true plant needs (a property of plant, demand and window,
#: not of the controller: :func:`read_required`).
NATIVE_REQUIRED = "u_req_V"
#: Native series column → record column.
SERIES_COLUMNS = {
    "y1_m": "y1",
    "y2_m": "y2",
    "u1_V": "u1",
    "u2_V": "u2",
    "d1_m_s2": "d1",
    "d2_m_s2": "d2",
    "d1hat_m_s2": "d1_hat",
    "d2hat_m_s2": "d2_hat",
    "pL1_Pa": "pL1",
    "pL2_Pa": "pL2",
    "y1d_m": "y1_ref",
    "y2d_m": "y2_ref",
}

#: One actuator's row of the native table: metric → (value, printed decimals); or the failure text.
NativeActuator = dict[str, tuple[float, int]] | str


@dataclass(frozen=True)
class NativeRun:
    """The native closed loop's run of one configuration."""

    actuators: tuple[NativeActuator, NativeActuator]
    series: Path | None = None  #: its 1 kHz series CSV, if written.


@dataclass(frozen=True)
class MetricAgreement:
    max_rel: float
    ok: bool
    metric: str  #: the metric out of tolerance (or the largest relative difference).


@dataclass(frozen=True)
class TrajectoryAgreement:
    max_rel: float
    signal: str
    samples: int
    ok: bool
    per_signal: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class NativeComparison:
    """An FMU run against its native counterpart."""

    native_max_e_mm: tuple[float, float] | None  #: None if the native run failed.
    metrics: MetricAgreement
    trajectory: TrajectoryAgreement | None

    @property
    def ok(self) -> bool:
        return self.metrics.ok and (self.trajectory is None or self.trajectory.ok)


class NativeUnavailable(RuntimeError):
    """The native closed-loop binary cannot be built or run, or its output cannot be read."""


def build(cargo_dir: Path | None = None) -> Path:
    """Build the native binary (release) in the cargo workspace at or above `cargo_dir` (default:
    the working directory) and return its path."""
    cmd = ["cargo", "build", "--release", "-p", PACKAGE, "--bin", BIN, "--message-format=json-render-diagnostics"]
    try:
        p = subprocess.run(cmd, cwd=cargo_dir, capture_output=True, text=True, check=False)
    except FileNotFoundError as exc:
        raise NativeUnavailable(f"cargo not found ({exc})") from None
    if p.returncode != 0:
        raise NativeUnavailable(f"`{' '.join(cmd[:7])}` failed:\n{p.stderr[-2000:]}")
    for line in p.stdout.splitlines():
        try:
            msg = json.loads(line)
        except json.JSONDecodeError:
            continue
        if msg.get("reason") == "compiler-artifact" and msg.get("target", {}).get("name") == BIN:
            exe = msg.get("executable")
            if exe:
                return Path(exe)
    raise NativeUnavailable(f"cargo built no executable named {BIN}")


def series_name(case: str, controller: str, preset: str, load_model: str, rate_hz: float) -> str:
    return f"series_{case}_{controller}_{preset}_{load_model}_{rate_hz:g}Hz.csv"


def run(exe: Path, step: float, velocity_source: str, out_dir: Path, threads: int, stop_time: float) -> Path:
    """Run the native table for one communication step (control rate 1/step); returns out_dir."""
    rate = 1.0 / step
    out_dir.mkdir(parents=True, exist_ok=True)
    cmd = [
        str(exe),
        "--rate",
        f"{rate:g}",
        "--cases",
        "1,2",
        "--out",
        str(out_dir),
        "--series",
        "--threads",
        str(max(1, threads)),
        "--velocity",
        velocity_source,
        "--duration",
        f"{stop_time:g}",
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    # Exit code 3: some run failed; its row says so and the others are still comparable.
    if p.returncode not in (0, 3) or not (out_dir / "results.csv").is_file():
        raise NativeUnavailable(f"`{' '.join(cmd)}` exited {p.returncode}:\n{p.stderr[-2000:]}")
    (out_dir / "stdout.txt").write_text(p.stdout)
    return out_dir


def _decimals(s: str) -> int:
    s = s.strip()
    if "e" in s.lower():
        return 17
    return len(s.split(".", 1)[1]) if "." in s else 0


def read_table(path: Path) -> dict[tuple[str, str, str, str, float], list[NativeActuator | None]]:
    """Native results.csv → {(case, controller, preset, load_model, rate_hz): [act1, act2]}."""
    out: dict = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            try:
                key = (
                    row["case"],
                    row["controller"],
                    row["preset"],
                    row["load"],
                    float(row["rate_Hz"]),
                )
                act = int(row["act"])
            except (KeyError, ValueError) as exc:
                raise NativeUnavailable(f"{path}: unexpected row {row} ({exc})") from None
            entry = out.setdefault(key, [None, None])
            first = row["max|e|_mm"]
            if first.startswith("FAILED"):
                entry[act - 1] = first
                continue
            entry[act - 1] = {NATIVE_METRIC[h]: (float(row[h]), _decimals(row[h])) for h in NATIVE_METRIC}
    return out


def read_required(path: Path) -> dict[tuple[str, str], tuple[float, float]]:
    """Native results.csv → {(case, load_model): (required max|u| 1, 2) (V)} (the nominal plant's)."""
    out: dict = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            cell = row.get(NATIVE_REQUIRED, "")
            if not cell:
                continue
            entry = out.setdefault((row["case"], row["load"]), [math.nan, math.nan])
            entry[int(row["act"]) - 1] = float(cell)
    return {k: (v[0], v[1]) for k, v in out.items() if not any(math.isnan(x) for x in v)}


def read_series(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    with open(path, newline="") as fh:
        r = csv.reader(fh)
        head = next(r)
        data = np.array([[float(x) for x in row] for row in r], dtype=float)
    cols = {h: data[:, j] for j, h in enumerate(head)}
    return cols["t_s"], {SERIES_COLUMNS[h]: v for h, v in cols.items() if h in SERIES_COLUMNS}


def compare_trajectories(t: np.ndarray, rec: np.ndarray, series_path: Path, step: float) -> TrajectoryAgreement:
    """Discrepancy of the FMU record against a native series (see the module docstring)."""
    ts, sig = read_series(series_path)
    idx = np.rint(ts / step).astype(np.int64)
    if np.any(np.abs(idx * step - ts) > 1e-9 * np.maximum(1.0, ts)) or idx.max() >= len(t) - 1:
        raise NativeUnavailable(f"{series_path.name}: sample times do not fall on the FMU grid")
    worst, worst_name = 0.0, ""
    per = {}
    for name, v in sig.items():
        f = rec[idx, COL[name]]
        scale = float(np.max(np.abs(v)))
        d = float(np.max(np.abs(f - v)))
        rel = d / scale if scale > 0 else d
        per[name] = rel
        if rel > worst:
            worst, worst_name = rel, name
    return TrajectoryAgreement(max_rel=worst, signal=worst_name, samples=int(len(ts)), ok=worst <= TRAJ_TOL, per_signal=per)


def compare_metrics(fmu, native: list) -> MetricAgreement:
    """Per-metric agreement within the native table's printed precision (`fmu`: ActuatorMetrics ×2)."""
    worst, worst_name, ok = 0.0, "", True
    for a, n in zip(fmu, native, strict=True):
        if not isinstance(n, dict):
            return MetricAgreement(max_rel=math.inf, ok=False, metric=f"native run failed: {n}")
        for k, (b, dec) in n.items():
            x = getattr(a, k)
            tol = 0.5 * 10.0 ** (-dec) + METRIC_REL_TOL * abs(b)
            diff = abs(x - b)
            if diff > tol:
                ok = False
                worst_name = k
            rel = diff / abs(b) if b else diff
            if rel > worst:
                worst = rel
                if ok:
                    worst_name = k
    return MetricAgreement(max_rel=worst, ok=ok, metric=worst_name)


def compare(res, fmu_metrics, entry: NativeRun) -> NativeComparison:
    """The FMU run `res` (a cosim.Result with its metrics) against the native run `entry`."""
    nat = entry.actuators
    plain = None
    if all(isinstance(n, dict) for n in nat):
        plain = tuple(n["max_e_mm"][0] for n in nat)  # type: ignore[index]
    traj = None
    if entry.series is not None and plain is not None:
        traj = compare_trajectories(res.t, res.rec, entry.series, res.config.step)
    return NativeComparison(native_max_e_mm=plain, metrics=compare_metrics(fmu_metrics, list(nat)), trajectory=traj)


def per_step_us(stdout: str) -> float | None:
    """Native compute per control step (µs, controller + plant) from the binary's summary line
    "N runs of D s at R Hz in W s wall (S s summed over runs, T threads)"."""
    m = re.search(r"(\d+) runs of ([\d.]+) s at ([\d.]+) Hz in [\d.]+ s wall \(([\d.]+) s summed", stdout)
    if not m:
        return None
    runs, dur, rate, summed = int(m[1]), float(m[2]), float(m[3]), float(m[4])
    steps = runs * round(dur * rate)
    return 1e6 * summed / steps if steps else None


def comparable(cfg) -> bool:
    """Whether the native table runs `cfg` as it is: a paper case, the preset unchanged, ideal sensors."""
    return (
        cfg.demand.name in ("case1", "case2")
        and not cfg.controller_params
        and not cfg.plant_params
        and cfg.derivative_method is None
        and cfg.sensing.ideal
    )


def prepare(
    configs, out_dir: Path, jobs: int, log=print
) -> tuple[dict[str, NativeRun], dict[float, float], dict[tuple[str, str, float], tuple[float, float]]]:
    """Build and run the native loop for every (step, velocity source, stop time) the FMU configs use.

    Returns ({config.key: NativeRun}, {step: native µs per control step}, {(case, load model, stop
    time): the nominal plant's required max|u| per actuator (V)}).
    """
    exe = build()
    todo = [c for c in configs if comparable(c)]
    groups = sorted({(c.step, c.effective_velocity_source, c.stop_time) for c in todo})
    found: dict[str, NativeRun] = {}
    timing: dict[float, float] = {}
    required: dict[tuple[str, str, float], tuple[float, float]] = {}
    for step, vs, stop in groups:
        d = out_dir / f"native_h{step:g}_{vs}"
        log(f"native closed loop: {exe.name} --rate {1 / step:g} --velocity {vs} ...", flush=True)
        t0 = time.perf_counter()
        run(exe, step, vs, d, jobs, stop)
        table = read_table(d / "results.csv")
        for (case, load), req in read_required(d / "results.csv").items():
            required.setdefault((case, load, stop), req)
        us = per_step_us((d / "stdout.txt").read_text())
        if us is not None:
            timing[step] = us
        log(f"native closed loop: {len(table)} runs in {time.perf_counter() - t0:.1f} s -> {d}", flush=True)
        for c in todo:
            if (c.step, c.effective_velocity_source, c.stop_time) != (step, vs, stop):
                continue
            key = (c.demand.name, c.controller, c.effective_preset, c.load_model, 1.0 / step)
            nat = table.get(key) or next(
                (v for k, v in table.items() if k[:4] == key[:4] and abs(k[4] - key[4]) < 1e-6 * key[4]), None
            )
            if nat is None or None in nat:
                continue
            sp = d / series_name(*key)
            found[c.key] = NativeRun(actuators=(nat[0], nat[1]), series=sp if sp.is_file() else None)
    return found, timing, required
