"""The SSP of the closed loop (target/ssp/EhaArmClosedLoop.ssp) in a second co-simulation engine,
DNV's libcosim (libcosimpy), beside fmpy.

libcosim's fixed-step algorithm is a Jacobi master: every component steps from t to t + h on the
inputs transferred after the previous step, then the outputs are transferred. The controller
still samples the plant at t (the plant's outputs after its step to t) and the demand at t, but
the plant integrates over [t, t + h] with the voltage the controller computed one step earlier,
u(t - h) (u = 0 over the first step). The project's convention (README "Sampling convention")
steps the controller first and the plant second (Gauss-Seidel), so u(t) acts over [t, t + h]:
libcosim adds one communication step of delay to the loop. ``fmpy_loop(jacobi=True)`` is that
same Jacobi loop in fmpy, which libcosim must reproduce to rounding; the Gauss-Seidel loop
differs by what one step of delay does to the tracking error (measured by the main job and
printed with the rows).

Run as the main job's step: ``python tests/python/ssp_engines.py [STOP_TIME] [STEP]``.
"""

from __future__ import annotations

import shutil
import sys
import zipfile
from pathlib import Path

import numpy as np

from eha_validation.cosim import DEMAND, MEASURED

ROOT = Path(__file__).resolve().parents[2]
SSP = ROOT / "target" / "ssp" / "EhaArmClosedLoop.ssp"
#: Columns of a run: one row per communication point t_k (plant at t_k, u(t_k) computed there).
COLUMNS = ("t", "y1", "y2", "u1", "u2", "e1", "e2")
NS_PER_S = 1_000_000_000


def libcosim_loop(ssp_dir: Path, stop_time: float, step: float) -> np.ndarray:
    """The unpacked SSP run in libcosim with its default parameter sets."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    # libcosim does not support FMI Enumerations and says so for each one, then ignores the
    # parameter sets (they select Enumerations): the components run at their start values.
    log_output_level(CosimLogLevel.ERROR)
    h = round(step * NS_PER_S)
    ex = CosimExecution.from_ssp_file(str(ssp_dir), step_size=h)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    ref = {
        name: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for name, i in idx.items()
    }
    plant = [ref["plant"][n] for n in ("y1", "y2")]
    ctl = [ref["controller"][n] for n in ("u1", "u2", "e1", "e2")]
    n = round(stop_time / step)
    rows = np.full((n + 1, len(COLUMNS)), np.nan)
    for k in range(n + 1):
        rows[k, 0] = k * step
        # libcosim initialises the components in its first step: no outputs before it.
        if k:
            rows[k, 1:3] = obs.last_real_values(idx["plant"], plant)
        if k == n:
            break
        assert ex.step(), f"libcosim step {k} failed"
        # After the step to t_{k+1}: the controller's outputs are the ones computed at t_k.
        rows[k, 3:7] = obs.last_real_values(idx["controller"], ctl)
    return rows


def fmpy_loop(fmu_dir: Path, stop_time: float, step: float, jacobi: bool) -> np.ndarray:
    """The same system in fmpy with the three packaged FMUs at their start values: Gauss-Seidel
    (controller first, the project's convention) or Jacobi (as libcosim)."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    fmus = {}
    for name, mid in (("demand", "EhaDemand"), ("controller", "EhaController"), ("plant", "EhaArmPlant")):
        path = fmu_dir / f"{mid}.fmu"
        md = fmpy.read_model_description(str(path))
        unzip = fmpy.extract(str(path))
        f = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=mid, instanceName=name)
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        fmus[name] = (f, {v.name: v.valueReference for v in md.modelVariables})
    (dem, dv), (ctl, cv), (pl, pv) = fmus["demand"], fmus["controller"], fmus["plant"]
    n = round(stop_time / step)
    rows = np.full((n + 1, len(COLUMNS)), np.nan)
    u = [0.0, 0.0]
    for k in range(n + 1):
        t = k * step
        y = pl.getReal([pv[m] for m in MEASURED])
        d = dem.getReal([dv[m] for m in DEMAND])
        rows[k, :3] = (t, y[MEASURED.index("y1")], y[MEASURED.index("y2")])
        if k == n:
            break
        ctl.setReal([cv[m] for m in MEASURED + DEMAND], y + d)
        ctl.doStep(t, step)
        out = ctl.getReal([cv[m] for m in ("u1", "u2", "e1", "e2")])
        rows[k, 3:] = out
        applied = u if jacobi else out[:2]
        pl.setReal([pv[m] for m in DEMAND + ["u1", "u2"]], d + list(applied))
        pl.doStep(t, step)
        dem.doStep(t, step)
        u = out[:2]
    for f, _ in fmus.values():
        f.terminate()
        f.freeInstance()
        shutil.rmtree(f.unzipDirectory, ignore_errors=True)  # fmpy.extract's temporary folder
    return rows


def start_items(fmu_dir: Path) -> str:
    """What the system runs at its start values (libcosim ignores the parameter sets): the
    Enumerations' start items, read from the packaged FMUs' modelDescriptions."""
    import fmpy

    from eha_validation.fmu import enumeration_items

    def item(mid: str, variable: str) -> str:
        md = fmpy.read_model_description(str(fmu_dir / f"{mid}.fmu"))
        start = int(next(v.start for v in md.modelVariables if v.name == variable))
        return next(name for name, code in enumeration_items(md, variable).items() if code == start)

    return (f"demand {item('EhaDemand', 'source')}, {item('EhaController', 'controller')}, "
            f"preset {item('EhaController', 'preset')}, {item('EhaArmPlant', 'load_model')} load")


def unpack(ssp: Path, into: Path) -> Path:
    with zipfile.ZipFile(ssp) as z:
        z.extractall(into)
    return into


def main(argv: list[str]) -> int:
    import tempfile

    stop_time = float(argv[0]) if argv else 10.0
    step = float(argv[1]) if len(argv) > 1 else 1e-4
    if not SSP.is_file():
        print(f"{SSP} not found: build it with `cargo run --release -p eha-packager`", file=sys.stderr)
        return 1
    fmu_dir = ROOT / "target" / "fmu"
    with tempfile.TemporaryDirectory() as tmp:
        runs = {
            "libcosim (SSP, fixed-step = Jacobi)": libcosim_loop(unpack(SSP, Path(tmp)), stop_time, step),
            "fmpy, Jacobi": fmpy_loop(fmu_dir, stop_time, step, jacobi=True),
            "fmpy, Gauss-Seidel (the convention)": fmpy_loop(fmu_dir, stop_time, step, jacobi=False),
        }
    window = slice(round(1.0 / step), None)
    print(f"\nEhaArmClosedLoop.ssp: {start_items(fmu_dir)}; {stop_time:g} s at h = {step:g} s; "
          "metrics over t >= 1 s")
    print("| engine, master | max|e1| (mm) | max|e2| (mm) | max|u1| (V) | max|u2| (V) | max|Δy| vs libcosim (m) |")
    print("|---|---|---|---|---|---|")
    ref = runs["libcosim (SSP, fixed-step = Jacobi)"]
    for name, r in runs.items():
        e = np.nanmax(np.abs(r[window, 5:7]), axis=0) * 1e3
        u = np.nanmax(np.abs(r[window, 3:5]), axis=0)
        dy = np.nanmax(np.abs(r[1:, 1:3] - ref[1:, 1:3]))
        print(f"| {name} | {e[0]:.4g} | {e[1]:.4g} | {u[0]:.4g} | {u[1]:.4g} | {dy:.2e} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
