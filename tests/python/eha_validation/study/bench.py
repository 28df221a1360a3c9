"""``eha-validation study-bench``: the study's throughput, measured (a benchmark, not a test).

For the same K runs (samples 0..K-1 of a study file's first combination, default the main job's
study) it measures:

* the bare co-simulation: the K runs one after another in this process through
  :func:`cosim.run` (fresh instances each, no Dask) — wall time per run;
* the study on a LocalCluster with 1 and with 2 worker processes (the cluster is started before
  the clock starts; everything from submitting the first run to the last row written counts) —
  runs per hour, the scaling from 1 to 2 workers, and the overhead of the 1-worker study over the
  bare co-simulation in two figures: *per run*, from the spacing of the rows' arrivals after the
  first (what every further run costs: the worker's run, its row, Dask's dispatch), and for the
  whole study of K runs, which adds the study's start-up once (client, the FMUs' broadcast, each
  worker's import of this package, extraction of the FMUs and reset check, ~0.4 s measured);
* with ``--dask-defaults``, also the 1-worker study with distributed's default worker
  configuration (statistical profiler on, ``MALLOC_TRIM_THRESHOLD_``, fast monitors) instead of
  the study's (``run.QUIET_WORKERS``): what the study's configuration gains;
* the native Rust closed loop (``eha-closed-loop``, the same controller and plant without FMI or
  Python) — runs per hour on one core, the ceiling;
* how many worker processes (cores) a 10 000-run study of this kind needs to finish within an hour,
  from the 2-worker rate per worker.

Writes the figures to stdout and ``<out>/bench.md``. The machine's load average is printed beside
them: on a shared machine the numbers move with it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import subprocess
import tempfile
import time
from pathlib import Path

from .. import cosim, native
from ..fmu import ExtractedFmu, fmu_paths
from . import load
from .run import dask_defaults, local_cluster, run_study
from .worker import PlantProbe, buildable_draw, run_config, thread_usage

RUNS_TARGET = 10_000


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="eha-validation study-bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--study", type=Path, default=Path("tests") / "python" / "studies" / "default.toml")
    ap.add_argument("--runs", type=int, default=12, help="K, the runs of each measurement (default 12)")
    ap.add_argument("--fmu-dir", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=Path("target") / "study")
    ap.add_argument("--rounds", type=int, default=2, help="interleaved rounds; the best of each measurement is kept")
    ap.add_argument("--no-native", action="store_true", help="skip the native closed loop")
    ap.add_argument(
        "--dask-defaults",
        action="store_true",
        help="also measure 1 worker with distributed's default worker configuration instead of the study's",
    )
    ap.add_argument(
        "--alternate",
        type=int,
        default=0,
        metavar="N",
        help="also N single runs alternated between this process, a study worker and (with --dask-defaults) a "
        "worker with distributed's defaults: minimum and median per run (robust to a shared machine's load)",
    )
    return ap.parse_args(argv)


def bare(spec, k: int, fmu_dir) -> tuple[float, float, float]:
    """(wall, CPU, CPU) seconds per run of the bare co-simulation (fresh instances, this process),
    on the plants the study runs (with ``redraw_unbuildable``, drawn before the clock starts)."""
    c, p = fmu_paths(fmu_dir)
    fmus = (ExtractedFmu.open(c), ExtractedFmu.open(p))
    combo = spec.combos[0]
    demand = spec.demand(combo)
    probe = PlantProbe(fmus[1]) if spec.redraw_unbuildable else None
    try:
        draws = [buildable_draw(spec, i, probe)[0] for i in range(k)]
        t0, c0 = time.perf_counter(), time.process_time()
        for i in range(k):
            try:
                cosim.run(run_config(spec, combo, i, draws[i], demand), *fmus)
            except Exception:  # noqa: BLE001 - a refused sample costs what it costs, as in the study
                pass
        cpu = (time.process_time() - c0) / k
        return (time.perf_counter() - t0) / k, cpu, cpu
    finally:
        if probe is not None:
            probe.close()
        for f in fmus:
            f.close()


def on_cluster(spec, workers: int, fmu_dir, worker_config=None) -> tuple[float, float, float, float]:
    """(wall seconds for the study's runs, wall seconds per run after the first row, CPU seconds
    per run of the worker process, of the run's own thread) on a LocalCluster of `workers`
    processes (`worker_config`: Dask settings over the study's own)."""
    with local_cluster(workers, worker_config=worker_config) as cl:
        with tempfile.TemporaryDirectory() as tmp:
            res = run_study(spec, Path(tmp), fmu_dir, scheduler=cl.scheduler_address, progress=False, report=False, log=lambda *a, **k: None)
    n = max(len(res.timing), 1)
    arr = res.arrivals
    per_run = (arr[-1] - arr[0]) / (len(arr) - 1) if len(arr) > 1 else res.wall
    return res.wall, per_run, sum(t["cpu_s"] for t in res.timing) / n, sum(t["thread_cpu_s"] for t in res.timing) / n


_BARE: dict = {}


def _bare_init(spec, fmu_dir) -> None:
    """In the plain process of :func:`alternating`: the FMUs, the draws and the demand."""
    c, p = fmu_paths(fmu_dir)
    fmus = (ExtractedFmu.open(c), ExtractedFmu.open(p))
    probe = PlantProbe(fmus[1]) if spec.redraw_unbuildable else None
    draws = [buildable_draw(spec, i, probe)[0] for i in range(spec.n)]
    _BARE.update(spec=spec, fmus=fmus, draws=draws, demand=spec.demand(spec.combos[0]))
    _BARE["blobs"] = (c.read_bytes(), p.read_bytes())


def _bare_close() -> None:
    """In the plain process: remove its extracted FMUs (the pool is terminated, not exited)."""
    for f in _BARE.pop("fmus", ()):
        f.close()
    from . import worker

    worker._close_state()


def _study_run_here(i: int) -> tuple:
    """The study's run of sample `i` (:func:`worker.run_row`: reused instances, metrics, row) in
    the plain process, no Dask: what the study does per run beyond the co-simulation."""
    from .worker import run_row

    _, tm = run_row(_BARE["spec"], 0, i, _BARE["blobs"])
    return tm["wall_s"], tm["thread_cpu_s"], tm["cpu_s"], tm["page_faults"], tm["voluntary_switches"]


def _bare_run(i: int) -> tuple:
    """One bare run of sample `i` in the plain process: (wall, thread CPU, process CPU) seconds,
    page faults, voluntary context switches."""
    import resource

    spec = _BARE["spec"]
    ru0 = resource.getrusage(resource.RUSAGE_THREAD)
    t0, c0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
    cosim.run(run_config(spec, spec.combos[0], i, _BARE["draws"][i], _BARE["demand"]), *_BARE["fmus"])
    wall, thread, process = time.perf_counter() - t0, time.thread_time() - c0, time.process_time() - p0
    use = thread_usage(ru0)
    return wall, thread, process, use["page_faults"], use["voluntary_switches"]


def alternating(spec, n: int, fmu_dir, with_defaults: bool) -> dict[str, list[tuple]]:
    """{measurement: [(wall s, CPU s of the run's thread, of its whole process, page faults and
    voluntary context switches of the run's thread)] per run}: `n`
    runs, each one sample run in turn bare in a plain Python process (fresh instances; a process of
    its own, since this one hosts the clusters' schedulers and nannies), as a task on a 1-worker
    LocalCluster of the study, and (`with_defaults`) on one with distributed's default worker
    configuration. A task's wall is the client's, from submission to result (Dask's dispatch
    included). Everything is started and warmed (FMUs extracted, reset check) first. Under a load
    that moves, neighbouring runs see the same machine: compare minima and medians."""
    import multiprocessing

    from distributed import Client

    from .worker import run_row

    c, p = fmu_paths(fmu_dir)
    blobs = (c.read_bytes(), p.read_bytes())
    configs = {"study worker": None}
    if with_defaults:
        configs["worker with distributed's defaults"] = dask_defaults()
    clusters, clients, scattered = {}, {}, {}
    out: dict[str, list[tuple]] = {"bare": [], "study's run in the plain process": []}
    plain = multiprocessing.get_context("spawn").Pool(1, initializer=_bare_init, initargs=(spec, fmu_dir))
    try:
        plain.apply(_bare_run, (0,))  # warm-up
        plain.apply(_study_run_here, (0,))
        for name, cfg in configs.items():
            clusters[name] = local_cluster(1, worker_config=cfg)
            clients[name] = Client(clusters[name])
            scattered[name] = clients[name].scatter(blobs, broadcast=True, hash=False)
            clients[name].submit(run_row, spec, 0, 0, scattered[name], pure=False).result()  # warm-up
            out[name] = []
        for j in range(n):
            i = j % spec.n
            out["bare"].append(plain.apply(_bare_run, (i,)))
            out["study's run in the plain process"].append(plain.apply(_study_run_here, (i,)))
            for name in configs:
                t0 = time.perf_counter()
                _, tm = clients[name].submit(run_row, spec, 0, i, scattered[name], pure=False).result()
                wall = time.perf_counter() - t0
                out[name].append((wall, tm["thread_cpu_s"], tm["cpu_s"], tm["page_faults"], tm["voluntary_switches"]))
    finally:
        try:
            plain.apply(_bare_close)
        finally:
            plain.terminate()
        for name in clusters:
            clients[name].close()
            clusters[name].close()
    return out


def alternating_table(runs: dict[str, list[tuple]]) -> list[str]:
    """Minimum / median per run of each measurement of :func:`alternating`, and against bare."""
    import statistics

    def stats(v, j):
        x = [r[j] for r in v]
        return min(x), statistics.median(x)

    lines = [
        "| per run, alternated | wall min / median (s) | vs bare | the run's thread CPU min / median (s) | vs bare "
        "| its process's CPU min / median (s) | vs bare | page faults (median) | voluntary context switches (median) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, v in runs.items():
        cells = [f"{name} ({len(v)} runs)"]
        for j in range(3):
            lo, med = stats(v, j)
            blo, bmed = stats(runs["bare"], j)
            cells.append(f"{lo:.3f} / {med:.3f}")
            cells.append("—" if name == "bare" else f"{100 * (lo / blo - 1):+.1f} % / {100 * (med / bmed - 1):+.1f} %")
        cells += [f"{stats(v, 3)[1]:.0f}", f"{stats(v, 4)[1]:.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def native_runs_per_hour() -> tuple[float, str]:
    """Native closed-loop runs per hour on one core, and the command measured."""
    exe = native.build()
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [str(exe), "--rate", "10000", "--cases", "2", "--threads", "1", "--duration", "10", "--out", tmp]
        p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    import re

    m = re.search(r"(\d+) runs of ([\d.]+) s at ([\d.]+) Hz in ([\d.]+) s wall \(([\d.]+) s summed", p.stdout)
    if not m:
        raise RuntimeError(f"`{' '.join(cmd)}` printed no summary line:\n{p.stdout[-1500:]}\n{p.stderr[-1500:]}")
    runs, summed = int(m[1]), float(m[5])
    return 3600.0 * runs / summed, " ".join(["eha-closed-loop"] + cmd[1:-2])


def main(argv: list[str]) -> int:
    a = parse_args(argv)
    spec = load(a.study, a.fmu_dir)
    spec = dataclasses.replace(spec, name="bench", n=a.runs, combos=spec.combos[:1])
    k = a.runs
    load0 = os.getloadavg()[0]
    print(f"{k} runs of {spec.combos[0].key}, {spec.stop_time:g} s each ({spec.source})", flush=True)
    if a.rounds < 1:  # only the alternated runs
        lines = [
            f"# Study per-run cost, alternated ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.cpu_count()} cores)",
            "",
            f"Samples 0..{k - 1} of `{spec.combos[0].key}` from `{spec.source}`, {spec.stop_time:g} s each. Command: "
            f"`eha-validation study-bench --runs {k} --rounds 0 --alternate {a.alternate}"
            f"{' --dask-defaults' if a.dask_defaults else ''}`.",
            "",
        ]
        lines += alternating_table(alternating(spec, a.alternate, a.fmu_dir, a.dask_defaults))
        lines += ["", f"- 1-min load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end"]
        return _write(a.out, lines)
    # Interleaved rounds, the best of each kept: on a shared machine the load moves between them.
    def bare_measurement():
        per_run, cpu, thread = bare(spec, k, a.fmu_dir)
        return per_run * k, per_run, cpu, thread

    measurements = [
        ("bare", bare_measurement),
        ("1 worker", lambda: on_cluster(spec, 1, a.fmu_dir)),
        ("2 workers", lambda: on_cluster(spec, 2, a.fmu_dir)),
    ]
    if a.dask_defaults:
        defaults = dask_defaults()
        measurements.append(("1 worker, distributed's defaults", lambda: on_cluster(spec, 1, a.fmu_dir, defaults)))
    bests: dict[str, tuple[float, float, float, float]] = {}
    for rnd in range(1, a.rounds + 1):
        for name, fn in measurements:
            wall, per_run, cpu, thread = fn()
            print(
                f"round {rnd}, {name}: {wall:.2f} s for {k} runs ({3600 * k / wall:.0f} runs/h), "
                f"{per_run:.3f} s per run after the first, {cpu:.3f} s CPU/run ({thread:.3f} in the run's thread)",
                flush=True,
            )
            if name not in bests or wall < bests[name][0]:
                bests[name] = (wall, per_run, cpu, thread)
    (t_bare, _, cpu_bare, _), (t1, r1, cpu1, th1), (t2, r2, cpu2, th2) = bests["bare"], bests["1 worker"], bests["2 workers"]
    per_bare = t_bare / k
    overhead_run = r1 / per_bare - 1.0
    overhead_study = t1 / t_bare - 1.0
    scaling = t1 / t2
    per_worker = 3600 * k / t2 / 2
    cores = math.ceil(RUNS_TARGET / per_worker)
    cores_cpu = math.ceil(RUNS_TARGET * cpu1 / 3600)
    lines = [
        f"# Study throughput ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.cpu_count()} cores)",
        "",
        f"K = {k} runs: samples 0..{k - 1} of `{spec.combos[0].key}` from `{spec.source}`, {spec.stop_time:g} s each "
        f"at {spec.combos[0].control_rate:g} Hz. Command: `eha-validation study-bench --runs {k} --rounds {a.rounds}"
        f"{' --dask-defaults' if a.dask_defaults else ''}` (best of {a.rounds} interleaved rounds).",
        "",
        "| measurement | wall for K runs | runs/hour | wall per run after the first | CPU s per run (process / the run's thread) |",
        "|---|---|---|---|---|",
        f"| bare co-simulation (this process, fresh instances, no Dask) | {t_bare:.2f} s | {3600 * k / t_bare:.0f} | {per_bare:.3f} s | {cpu_bare:.3f} |",
    ]
    for name, (w, r, c, th) in bests.items():
        if name != "bare":
            lines.append(f"| study, LocalCluster, {name} | {w:.2f} s | {3600 * k / w:.0f} | {r:.3f} s | {c:.3f} / {th:.3f} |")
    tail = [
        "",
        f"- scaling 1 → 2 workers: {scaling:.2f}×",
        f"- overhead of the study (1 worker) over the bare co-simulation: per run {100 * overhead_run:+.1f} % "
        f"(after the first row); for the whole study of {k} runs {100 * overhead_study:+.1f} % "
        f"(start-up {t1 - (k - 1) * r1 - per_bare:.2f} s once, beyond the first run)",
    ]
    if "1 worker, distributed's defaults" in bests:
        wp, rp, cp, thp = bests["1 worker, distributed's defaults"]
        tail.append(
            f"- with distributed's default worker configuration: per run {100 * (rp / per_bare - 1):+.1f} %, "
            f"whole study {100 * (wp / t_bare - 1):+.1f} %; CPU per run {cp:.3f} s (the run's thread {thp:.3f} s)"
        )
    tail += [
        f"- cores for {RUNS_TARGET} such runs within an hour at the 2-worker rate per worker ({per_worker:.0f} runs/h): {cores}; "
        f"from the CPU time per run in a worker ({cpu1:.3f} s, what an unloaded core gives): {cores_cpu}",
        f"- per-run CPU of the study worker over the bare co-simulation: {100 * (cpu1 / cpu_bare - 1):+.1f} % "
        f"(the run's own thread: {100 * (th1 / cpu_bare - 1):+.1f} %)",
        f"- 1-min load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end",
    ]
    if not a.no_native:
        try:
            nat, cmd = native_runs_per_hour()
            lines.append(f"| native closed loop, 1 core (`{cmd}`) | {3600 / nat:.3f} s/run | {nat:.0f} | |")
        except (native.NativeUnavailable, RuntimeError) as exc:
            lines.append(f"| native closed loop | not measured ({str(exc).splitlines()[0]}) | | |")
    lines += tail
    if a.alternate:
        lines += ["", *alternating_table(alternating(spec, a.alternate, a.fmu_dir, a.dask_defaults))]
        lines.append(f"- 1-min load average {os.getloadavg()[0]:.1f} after the alternated runs")
    return _write(a.out, lines)


def _write(out: Path, lines: list[str]) -> int:
    text = "\n".join(lines) + "\n"
    print(text)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.md").write_text(text)
    return 0
