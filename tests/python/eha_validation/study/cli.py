"""``eha-validation study STUDY.toml [options]``: run, resume or repeat one run of a study."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import metrics, plots
from ..cosim import run
from ..fmu import ExtractedFmu, FmuError, fmu_paths
from . import load
from .run import run_study, tls_problem
from .spec import StudyError
from .worker import PlantProbe, buildable_draw, classify, run_config


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog="eha-validation study",
        description="Run a robustness study (a TOML study file: distributions over FMU parameters, sensing, "
        "demands, controllers, presets, rates) on Dask; results under OUT/<study name>/. A re-run resumes.",
    )
    ap.add_argument("study", type=Path, help="the study file (TOML)")
    ap.add_argument("--out", type=Path, default=Path("target") / "study", help="results root (default target/study)")
    ap.add_argument("--fmu-dir", type=Path, default=None, help="folder with the FMUs (default $EHA_FMU_DIR or target/fmu)")
    ap.add_argument(
        "--scheduler",
        default=None,
        help="address of a running Dask scheduler (tcp://HOST:PORT on a trusted network only: a tcp:// scheduler runs "
        "whatever code reaches it; tls://HOST:PORT with certificates from Dask's security configuration or the "
        "--tls-* options). Default: a LocalCluster with one worker process per core",
    )
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster worker processes (default: one per core)")
    ap.add_argument("--tls-ca-file", default=None, help="CA certificate for a tls:// scheduler")
    ap.add_argument("--tls-cert", default=None, help="client certificate for a tls:// scheduler")
    ap.add_argument("--tls-key", default=None, help="client key for a tls:// scheduler")
    ap.add_argument("--restart", action="store_true", help="discard the results of an earlier run of this study")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--sample", type=int, default=None, help="repeat one run alone (no Dask): its sample index")
    ap.add_argument("--combo", default=None, help="with --sample: the combination (controller/preset/demand/sensing/rate)")
    return ap.parse_args(argv)


def security_of(a: argparse.Namespace):
    """The ``distributed.Security`` of the --tls-* options (None without them: Dask's
    configuration applies). A given option wins, one not given comes from the configuration."""
    given = {
        k: v
        for k, v in (("tls_ca_file", a.tls_ca_file), ("tls_client_cert", a.tls_cert), ("tls_client_key", a.tls_key))
        if v
    }
    if not given:
        return None
    from distributed import Security

    return Security(require_encryption=True, **given)


def main(argv: list[str]) -> int:
    a = parse_args(argv)
    # Usage errors first, before the study and the FMUs are read.
    security = security_of(a)
    problem = tls_problem(a.scheduler, security)
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 2
    try:
        spec = load(a.study, a.fmu_dir)
    except StudyError as exc:
        for m in exc.messages:  # every mistake of the file at once, one line each
            print(f"error: {m}", file=sys.stderr)
        return 2
    except FmuError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for n in spec.notes:
        print(f"note: {n}")
    if a.sample is not None:
        return repeat(spec, a)
    try:
        result = run_study(
            spec, a.out, a.fmu_dir, a.scheduler, a.workers, security, a.restart, progress=not a.no_progress
        )
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    counts = ", ".join(f"{k} {v}" for k, v in result.counts().items() if v)
    print(f"study {spec.name}: {len(result.rows)} runs ({counts}); wrote {result.folder}/results.parquet, "
          f"results.csv, report.md, figures/")
    return 0


def repeat(spec, a) -> int:
    """One run again, in this process: its metrics, status and figure."""
    keys = [c.key for c in spec.combos]
    if a.combo is None and len(keys) == 1:
        a.combo = keys[0]
    if a.combo not in keys:
        print(f"error: --combo must be one of: {', '.join(keys)}", file=sys.stderr)
        return 2
    if not 0 <= a.sample < spec.n:
        print(f"error: --sample must be in 0..{spec.n - 1}", file=sys.stderr)
        return 2
    ci = keys.index(a.combo)
    combo = spec.combos[ci]
    c, p = fmu_paths(a.fmu_dir)
    fc, fp = ExtractedFmu.open(c), ExtractedFmu.open(p)
    probe = PlantProbe(fp) if spec.redraw_unbuildable else None
    try:
        values, redraws = buildable_draw(spec, a.sample, probe)
        cfg = run_config(spec, combo, a.sample, values, spec.demand(combo))
        print(f"{a.combo} sample {a.sample}: " + ", ".join(f"{k} = {v}" for k, v in values.items()))
        if spec.redraw_unbuildable:
            print(f"  {redraws} unbuildable draw(s) of this sample redrawn (plant FMU refused the mount)")
        res = run(cfg, fc, fp)
        status, msg = classify(res)
        m = metrics.compute(res.t, res.rec, res.u_max, cfg.has_observer, metrics.Window(*spec.metric_window))
        for i, mi in enumerate(m, start=1):
            print(f"  actuator {i}: " + ", ".join(f"{k} = {v:.6g}" for k, v in mi.as_dict().items()))
        print(f"  status {status}" + (f": {msg}" if msg else ""))
        fig = plots.run_figure(
            res, Path(a.out) / spec.name / "figures" / f"sample{a.sample}_{a.combo.replace('/', '_')}.png"
        )
        print(f"  figure {fig}")
    except FmuError as exc:
        print(f"  status fmu_error: {exc}")
    finally:
        if probe is not None:
            probe.close()
        fc.close()
        fp.close()
    return 0
