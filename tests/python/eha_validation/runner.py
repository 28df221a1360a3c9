"""Running many independent closed loops on all cores, one process per run at a time.

Each worker process extracts both FMUs once (its own private copies) and instantiates fresh
instances for every run, so runs share nothing. A worker returns only what the report needs
(:class:`RunSummary`: metrics, timing, the |e| envelope for the summary figure); it writes the
run's figure itself, so the 10⁵-row records never cross a process boundary.
"""

from __future__ import annotations

import atexit
import multiprocessing as mp
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import cosim, metrics, native, plots
from .fmu import ExtractedFmu, fmu_paths

_FMUS: tuple[ExtractedFmu, ExtractedFmu] | None = None
_FMU_DIR: str | None = None


@dataclass
class RunSummary:
    """What the report needs of one run; `error` is set (and the rest mostly empty) if it failed."""

    config: cosim.RunConfig
    metrics: tuple[metrics.ActuatorMetrics, metrics.ActuatorMetrics] | None = None
    timing: cosim.Timing | None = None
    u_max: float = float("nan")
    envelope_t: np.ndarray | None = None
    envelope: np.ndarray | None = None  #: |e| block maxima (blocks × 2, m), see plots.error_envelope.
    warnings: list[str] = field(default_factory=list)
    finite: bool = True
    wall: float = float("nan")
    native: native.NativeComparison | None = None
    figure: str | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def max_e_mm(self) -> float:
        """The larger of the two actuators' max|e| (mm)."""
        assert self.metrics is not None
        return max(m.max_e_mm for m in self.metrics)


def _init_worker(fmu_directory: str | None) -> None:
    global _FMUS, _FMU_DIR
    c, p = fmu_paths(fmu_directory)
    _FMUS = (ExtractedFmu.open(c), ExtractedFmu.open(p))
    _FMU_DIR = fmu_directory
    atexit.register(_close_worker)


def _close_worker() -> None:
    global _FMUS
    if _FMUS is not None:
        for f in _FMUS:
            f.close()
        _FMUS = None


def _fmus(fmu_directory: str | None) -> tuple[ExtractedFmu, ExtractedFmu]:
    if _FMUS is None or _FMU_DIR != fmu_directory:
        _close_worker()
        _init_worker(fmu_directory)
    assert _FMUS is not None
    return _FMUS


def run_one(
    cfg: cosim.RunConfig,
    fmu_directory: str | None = None,
    figure_dir: str | None = None,
    trace_dir: str | None = None,
    window: metrics.Window = metrics.DEFAULT_WINDOW,
    native_entry: native.NativeRun | None = None,
) -> RunSummary:
    """Run `cfg` in this process (extracting the FMUs on first use) and summarise it.

    `native_entry`: the native closed loop's run of the same configuration (:func:`native.prepare`);
    when given, the run is compared with it.
    """
    wall = time.perf_counter()
    res = cosim.run(cfg, *_fmus(fmu_directory))
    m = metrics.compute(res.t, res.rec, res.u_max, has_observer=cfg.has_observer, window=window)
    env_t, env = plots.error_envelope(res)
    out = RunSummary(
        config=cfg,
        metrics=m,
        timing=res.timing,
        u_max=res.u_max,
        envelope_t=env_t,
        envelope=env,
        warnings=[s for s in res.messages if not s.startswith("[OK]")],
        finite=bool(np.all(np.isfinite(res.rec[:-1]))),
    )
    if native_entry is not None:
        out.native = native.compare(res, m, native_entry)
    if figure_dir:
        out.figure = str(plots.run_figure(res, Path(figure_dir) / f"{cfg.key}.png", m))
    if trace_dir:
        Path(trace_dir).mkdir(parents=True, exist_ok=True)
        np.savez_compressed(
            Path(trace_dir) / f"{cfg.key}.npz", t=res.t, rec=res.rec, columns=np.array(cosim.COLUMNS)
        )
    out.wall = time.perf_counter() - wall
    return out


def run_all(
    configs: list[cosim.RunConfig],
    jobs: int,
    figure_dir: Path | None,
    trace_dir: Path | None = None,
    window: metrics.Window = metrics.DEFAULT_WINDOW,
    progress: Callable[[int, int, RunSummary], None] | None = None,
    natives: dict[str, native.NativeRun] | None = None,
    fmu_directory: str | Path | None = None,
) -> list[RunSummary]:
    """Run every config, `jobs` at a time; results come back in the order of `configs`.

    A run that raises is returned as a :class:`RunSummary` with its `error`, never raised.
    """
    fig = str(figure_dir) if figure_dir else None
    tr = str(trace_dir) if trace_dir else None
    fdir = str(fmu_directory) if fmu_directory is not None else None
    natives = natives or {}
    results: list[RunSummary | None] = [None] * len(configs)

    def failed(cfg, exc) -> RunSummary:
        return RunSummary(config=cfg, error=f"{type(exc).__name__}: {exc}")

    if jobs <= 1:
        for i, cfg in enumerate(configs):
            try:
                results[i] = run_one(cfg, fdir, fig, tr, window, natives.get(cfg.key))
            except Exception as exc:  # noqa: BLE001 - a failed run is reported, not fatal
                results[i] = failed(cfg, exc)
            if progress:
                progress(i + 1, len(configs), results[i])
        return results  # type: ignore[return-value]
    ctx = mp.get_context("spawn")  # no inherited FMU handles or matplotlib state
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_worker, initargs=(fdir,)) as pool:
        futs = {
            pool.submit(run_one, cfg, fdir, fig, tr, window, natives.get(cfg.key)): i for i, cfg in enumerate(configs)
        }
        done = 0
        for fut in as_completed(futs):
            i = futs[fut]
            try:
                results[i] = fut.result()
            except Exception as exc:  # noqa: BLE001 - a failed run is reported, not fatal
                results[i] = failed(configs[i], exc)
            done += 1
            if progress:
                progress(done, len(configs), results[i])
    return results  # type: ignore[return-value]
