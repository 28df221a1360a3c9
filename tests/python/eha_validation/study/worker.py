"""What runs on a Dask worker: one study run (a sample under a combination) through the master.

Each worker process keeps, across tasks, the two FMUs extracted once (from the bytes the client
broadcasts, so a remote worker needs no shared file system) and one :class:`cosim.LoopPair` that is
reset (fmi2Reset) between runs. Before the pair is trusted the worker checks that a reset instance
equals a fresh one: a short run on fresh instances, then a different run and the first again on
the reused pair, compared bit for bit. If they differ, the worker runs every sample on fresh
instances and says so in its timing rows.

A run never raises: it returns its row, with a status — ``ok``, ``fmu_error`` (an FMI call failed),
``nan`` (a non-finite signal, or the FMU refused one), ``end_stop`` (a cylinder reached its end
stop: the run finished but the controller lost the demand), ``timeout`` (the wall-clock limit) — and
a message.
"""

from __future__ import annotations

import hashlib
import math
import os
import socket
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import cosim, metrics
from ..demands import Demand, SineCase
from ..fmu import ExtractedFmu, FmuError, status_name
from . import sampling
from .spec import Combo, StudySpec

STATUSES = ("ok", "fmu_error", "nan", "end_stop", "timeout", "lost")


@dataclass
class WorkerState:
    digest: str
    fmus: tuple[ExtractedFmu, ExtractedFmu]
    reuse: bool  #: whether the reset check passed (instances reused with fmi2Reset)
    reset_check: str
    pair: cosim.LoopPair | None = None
    demands: dict[str, Demand] | None = None

    def loop_pair(self) -> cosim.LoopPair:
        if self.pair is None:
            self.pair = cosim.LoopPair(*self.fmus)
        return self.pair

    def drop_pair(self) -> None:
        if self.pair is not None:
            self.pair.close()
            self.pair = None


_STATE: WorkerState | None = None


def fmu_digest(blobs: tuple[bytes, bytes]) -> str:
    return hashlib.sha256(blobs[0] + b"\0" + blobs[1]).hexdigest()[:16]


def state(blobs: tuple[bytes, bytes]) -> WorkerState:
    """This process's state for these FMU bytes (extracted and checked on first use)."""
    global _STATE
    digest = fmu_digest(blobs)
    if _STATE is not None and _STATE.digest == digest:
        return _STATE
    if _STATE is not None:
        _STATE.drop_pair()
        for f in _STATE.fmus:
            f.close()
    folder = Path(tempfile.mkdtemp(prefix="eha-study-"))
    paths = []
    for name, blob in zip(("EhaController.fmu", "EhaArmPlant.fmu"), blobs, strict=True):
        (folder / name).write_bytes(blob)
        paths.append(folder / name)
    fmus = (ExtractedFmu.open(paths[0]), ExtractedFmu.open(paths[1]))
    ok, text = reset_check(fmus)
    _STATE = WorkerState(digest=digest, fmus=fmus, reuse=ok, reset_check=text, demands={})
    return _STATE


def reset_check(fmus: tuple[ExtractedFmu, ExtractedFmu]) -> tuple[bool, str]:
    """(passed, description): does a run after fmi2Reset equal the same run on fresh instances?"""
    probe = cosim.RunConfig(controller="cdob_backstepping", demand=SineCase(1), step=1e-4, stop_time=0.05)
    other = probe.with_(
        demand=SineCase(2),
        sensing=cosim.REALISTIC_SENSING,
        plant_params={"supply_pressure1": 3.0e6},
        controller_params={"u_max": 8.0},
    )
    try:
        fresh = cosim.run(probe, *fmus)
        with cosim.LoopPair(*fmus) as pair:
            pair.run(other)
            again = pair.run(probe)
    except Exception as exc:  # noqa: BLE001 - reported, fresh instances are used instead
        return False, f"reset check could not run ({type(exc).__name__}: {exc})"
    if np.array_equal(fresh.rec, again.rec):
        return True, "reset instance equals a fresh one (bit for bit, 500 steps after a different run)"
    diff = float(np.max(np.abs(fresh.rec - again.rec)))
    return False, f"reset instance differs from a fresh one (max |Δ| = {diff:g}); fresh instances used"


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def run_config(spec: StudySpec, combo: Combo, index: int, values: dict, demand: Demand) -> cosim.RunConfig:
    plant = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("plant.")}
    ctrl = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("controller.")}
    load_model = plant.pop("load_model", spec.load_model)
    return cosim.RunConfig(
        controller=combo.controller,
        demand=demand,
        load_model=load_model,
        preset=combo.preset,
        step=1.0 / combo.control_rate,
        stop_time=spec.stop_time,
        controller_params=ctrl,
        plant_params=plant,
        sensing=combo.sensing,
        sensing_seed=sampling.sensing_seed(spec, index),
        timeout=spec.timeout,
    )


def run_row(spec: StudySpec, combo_index: int, index: int, blobs: tuple[bytes, bytes]) -> tuple[dict, dict]:
    """Run sample `index` under combination `combo_index`: (results row, timing row)."""
    t0, cpu0, thread0 = time.perf_counter(), time.process_time(), time.thread_time()
    st = state(blobs)
    combo = spec.combos[combo_index]
    values = sampling.draw(spec, index)
    if combo.demand not in st.demands:
        st.demands[combo.demand] = spec.demand(combo)
    cfg = run_config(spec, combo, index, values, st.demands[combo.demand])
    status, message, m, steps, loop_s = "ok", "", None, 0, math.nan
    try:
        if st.reuse:
            res = st.loop_pair().run(cfg)
        else:
            res = cosim.run(cfg, *st.fmus)
        steps, loop_s = res.timing.steps, res.timing.total
        m = metrics.compute(res.t, res.rec, res.u_max, cfg.has_observer, metrics.Window(*spec.metric_window))
        status, message = classify(res)
    except cosim.RunTimeout as exc:
        st.drop_pair()
        status, message = "timeout", str(exc)
    except FmuError as exc:
        st.drop_pair()  # an instance after fmi2Error/Fatal is not reused
        text = str(exc)
        nonfinite = exc.status == 2 or "non-finite" in text.lower() or "nan" in text.lower()
        status, message = ("nan" if nonfinite else "fmu_error"), _one_line(text, exc.status)
    row = sampling.row(spec, combo_index, index, values, status, message, m)
    timing = {
        "row_id": row["row_id"],
        "worker": worker_name(),
        "reused_instances": st.reuse,
        "steps": steps,
        "loop_s": loop_s,
        "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - cpu0,  # the whole worker process while the run ran
        "thread_cpu_s": time.thread_time() - thread0,  # the run's own thread
    }
    return row, timing


def classify(res: cosim.Result) -> tuple[str, str]:
    rec = res.rec[:-1]
    if not np.all(np.isfinite(rec)):
        bad = int(np.argmax(~np.all(np.isfinite(rec), axis=1)))
        return "nan", f"non-finite signal at t = {res.t[bad]:.6g} s"
    if res.end_stops is not None:
        for i, stop in enumerate(res.end_stops, start=1):
            y = np.abs(res.rec[:, cosim.COL[f"y{i}"]])
            hit = np.nonzero(y >= stop)[0]
            if hit.size:
                return "end_stop", f"actuator {i} at its end stop (±{stop * 1e3:g} mm) from t = {res.t[hit[0]]:.6g} s"
    return "ok", ""


def _one_line(text: str, status: int | None) -> str:
    lines = [s.strip() for s in text.splitlines() if s.strip()]
    head = lines[0] if lines else "FMU error"
    detail = next((s for s in reversed(lines[1:]) if "[Error]" in s or "[Discard]" in s or "[Fatal]" in s), "")
    st = f" ({status_name(status)})" if status is not None and status_name(status) not in head else ""
    return (head + st + (" — " + detail if detail else ""))[:500]
