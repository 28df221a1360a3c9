"""Benchmark (it asserts no time): what the FMUs' logging costs an SSP engine per communication step.

Measures, each case in a fresh process (so that "default log level" is the engine's own default and
no engine state carries over), best of ``--repeat`` timed runs of ``--seconds`` simulated:

* libcosim (libcosimpy) running ``target/ssp/EhaArmClosedLoop.ssp`` (demand, controller, plant) at
  its default log level and at ERROR, in µs per communication step;
* libcosim's *floor*: the same engine, the same step, stepping three trivial FMUs wired in a ring.
  With ``--reference-fmus DIR`` (a checkout of github.com/modelica/Reference-FMUs, or
  ``$REFERENCE_FMUS``) and a C compiler, the floor is three Reference-FMUs ``Feedthrough`` FMUs
  (FMI 2.0, built here with ``cc``), their Float64 and Boolean outputs wired to the next one's
  inputs: an engine's cost with FMUs that do nothing. Without it, the floor is three instances of
  our own ``EhaDemand`` (the cheapest of our FMUs, no inputs, so no connections): always
  available, but it includes our FMI layer and the demand's sin/cos, so it is a higher floor;
* fmpy: the controller's round trip (SetReal of its 14 inputs, DoStep, GetReal of its Real
  outputs) with ``loggingOn`` false and true at fmi2Instantiate;
* OMSimulator, if its Python package imports (``pip install OMSimulator``); otherwise the reason.

The engines' console output (log messages) goes to /dev/null, the cheapest sink: in a terminal
the default log level costs more. Numbers depend on the machine and on what else runs: compare
them within one run.

    target/venv/bin/python tests/python/bench_ssp_logging.py [--seconds 2] [--step 1e-4]
        [--repeat 2] [--reference-fmus DIR] [--ssp PATH] [--fmu-dir DIR] [--json OUT] [--smoke]

``--smoke`` runs each case for a few steps only (what the suite's test does: it checks that the
benchmark runs and reports numbers, not how fast).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
NS_PER_S = 1_000_000_000
#: The Feedthrough variables wired output -> next instance's input (FMI 2.0 value references;
#: not the Int32 pair: libcosimpy 0.0.6's connect_integer_variables is broken).
FEEDTHROUGH_RING = {"real": [(8, 7), (10, 9)], "boolean": [(28, 27)]}


# ------------------------------------------------------------------------------------------------
# The cases, each run in its own process (``--case NAME``), writing one JSON result.
# ------------------------------------------------------------------------------------------------


def _time_steps(step_n, n: int, repeat: int) -> float:
    """Best wall time per step (µs) of ``repeat`` runs of ``step_n(n)``."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        step_n(n)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def _libcosim_level(level: str) -> None:
    if level == "error":
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

        log_output_level(CosimLogLevel.ERROR)


def case_libcosim_ssp(a: argparse.Namespace) -> dict:
    from libcosimpy.CosimExecution import CosimExecution

    _libcosim_level(a.level)
    with tempfile.TemporaryDirectory() as tmp:
        with zipfile.ZipFile(a.ssp) as z:
            z.extractall(tmp)
        ex = CosimExecution.from_ssp_file(tmp, step_size=round(a.step * NS_PER_S))
        return _run_libcosim(ex, a)


def case_libcosim_floor(a: argparse.Namespace) -> dict:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave

    _libcosim_level(a.level)
    ex = CosimExecution.from_step_size(step_size=round(a.step * NS_PER_S))
    fmu = Path(a.floor_fmu)
    idx = [ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name=f"f{i}")) for i in range(3)]
    if a.floor_kind == "feedthrough":
        connect = {"real": ex.connect_real_variables, "boolean": ex.connect_boolean_variables}
        for i, src in enumerate(idx):
            dst = idx[(i + 1) % len(idx)]
            for kind, pairs in FEEDTHROUGH_RING.items():
                for out_vr, in_vr in pairs:
                    connect[kind](src, out_vr, dst, in_vr)
    return _run_libcosim(ex, a)


def _run_libcosim(ex, a: argparse.Namespace) -> dict:
    # The first step initialises the components: not timed.
    if not ex.step(1):
        raise RuntimeError("libcosim: the first step failed")

    def step_n(n: int) -> None:
        if not ex.step(n):
            raise RuntimeError("libcosim: a step failed")

    return {"us_per_step": _time_steps(step_n, a.n, a.repeat), "steps": a.n}


def case_fmpy_controller(a: argparse.Namespace) -> dict:
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    from eha_validation.cosim import DEMAND, MEASURED

    path = str(Path(a.fmu_dir) / "EhaController.fmu")
    md = fmpy.read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    inputs = [vr[n] for n in MEASURED + DEMAND]
    unzip = fmpy.extract(path)
    try:
        f = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="EhaController",
                      instanceName="controller")
        f.instantiate(loggingOn=a.logging_on)
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        values = [0.0] * len(inputs)
        t = [0.0]

        def step_n(n: int) -> None:
            h = a.step
            for _ in range(n):
                f.setReal(inputs, values)
                f.doStep(t[0], h)
                f.getReal(outputs)
                t[0] += h

        us = _time_steps(step_n, a.n, a.repeat)
        f.terminate()
        f.freeInstance()
    finally:
        shutil.rmtree(unzip, ignore_errors=True)
    return {"us_per_step": us, "steps": a.n, "inputs": len(inputs), "outputs": len(outputs)}


def case_omsimulator(a: argparse.Namespace) -> dict:
    # The classic OMSimulator Python API (OMSimulator 2.x); not exercised where the package does
    # not install (see the report's "omsimulator" entry).
    from OMSimulator import OMSimulator  # noqa: F401  (ImportError: reported as unavailable)

    oms = OMSimulator()
    with tempfile.TemporaryDirectory() as tmp:
        oms.setTempDirectory(tmp)
        model, status = oms.importFile(str(a.ssp))
        if status:
            raise RuntimeError(f"OMSimulator: importFile answered {status}")
        oms.setResultFile(model, "")
        oms.setFixedStepSize(f"{model}.root", a.step)
        oms.setStopTime(model, (a.n * a.repeat + 2) * a.step)
        oms.instantiate(model)
        oms.initialize(model)
        t = [a.step]
        oms.stepUntil(model, t[0])

        def step_n(n: int) -> None:
            t[0] += n * a.step
            oms.stepUntil(model, t[0])

        us = _time_steps(step_n, a.n, a.repeat)
        oms.terminate(model)
        oms.delete(model)
    return {"us_per_step": us, "steps": a.n}


CASES = {
    "libcosim-ssp": case_libcosim_ssp,
    "libcosim-floor": case_libcosim_floor,
    "fmpy-controller": case_fmpy_controller,
    "omsimulator-ssp": case_omsimulator,
}


# ------------------------------------------------------------------------------------------------
# The floor FMU.
# ------------------------------------------------------------------------------------------------


def build_feedthrough(src: Path, into: Path) -> Path:
    """Reference-FMUs' Feedthrough as an FMI 2.0 FMU (linux64), compiled with ``cc``."""
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("no C compiler (cc) to build the Feedthrough FMU")
    stage = into / "Feedthrough"
    lib = stage / "binaries" / "linux64" / "Feedthrough.so"
    lib.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc, "-O2", "-shared", "-fPIC", "-DFMI_VERSION=2", "-DDISABLE_PREFIX",
           f"-I{src / 'include'}", f"-I{src / 'Feedthrough'}", str(src / "Feedthrough" / "model.c"),
           str(src / "src" / "fmi2Functions.c"), str(src / "src" / "cosimulation.c"), "-o", str(lib)]
    subprocess.run(cmd, check=True, capture_output=True)
    fmu = into / "Feedthrough.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(src / "Feedthrough" / "FMI2.xml", "modelDescription.xml")
        z.write(lib, "binaries/linux64/Feedthrough.so")
    return fmu


def floor_fmu(a: argparse.Namespace, tmp: Path) -> tuple[Path, str, str]:
    """(FMU, kind, description) of the floor: Feedthrough if it can be built, else EhaDemand."""
    why = "no Reference-FMUs checkout given (--reference-fmus or $REFERENCE_FMUS)"
    if a.reference_fmus:
        try:
            fmu = build_feedthrough(Path(a.reference_fmus), tmp)
            return fmu, "feedthrough", "3 x Reference-FMUs Feedthrough (FMI 2.0, cc -O2) in a ring"
        except (OSError, RuntimeError, subprocess.CalledProcessError) as e:
            why = f"the Feedthrough FMU could not be built: {e}"
    return (Path(a.fmu_dir) / "EhaDemand.fmu", "demand",
            f"3 x EhaDemand, unconnected (a higher floor: {why})")


# ------------------------------------------------------------------------------------------------
# The driver.
# ------------------------------------------------------------------------------------------------


def run_case(name: str, a: argparse.Namespace, **extra) -> dict:
    """Runs one case in a fresh process; its result, or {"error": ...}."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        args = [sys.executable, str(Path(__file__).resolve()), "--case", name, "--result", str(out),
                "--ssp", str(a.ssp), "--fmu-dir", str(a.fmu_dir), "--step", repr(a.step),
                "--n", str(a.n), "--repeat", str(a.repeat)]
        for k, v in extra.items():
            args += [f"--{k.replace('_', '-')}", str(v)]
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]))
        p = subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
        if p.returncode != 0 or not out.is_file():
            tail = p.stderr.decode(errors="replace").strip().splitlines()[-1:] or [f"exit {p.returncode}"]
            return {"error": tail[0]}
        return json.loads(out.read_text())


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated time per timed run (s)")
    ap.add_argument("--step", type=float, default=1e-4, help="communication step (s)")
    ap.add_argument("--repeat", type=int, default=2, help="timed runs per case (the best counts)")
    ap.add_argument("--ssp", type=Path, default=ROOT / "target" / "ssp" / "EhaArmClosedLoop.ssp")
    ap.add_argument("--fmu-dir", type=Path,
                    default=Path(os.environ.get("EHA_FMU_DIR", ROOT / "target" / "fmu")))
    ap.add_argument("--reference-fmus", default=os.environ.get("REFERENCE_FMUS"),
                    help="a Reference-FMUs checkout: the floor is its Feedthrough FMU")
    ap.add_argument("--json", type=Path, help="also write the results here")
    ap.add_argument("--smoke", action="store_true", help="a few steps per case (checks it runs)")
    # One case, in the child process.
    ap.add_argument("--case", choices=sorted(CASES), help=argparse.SUPPRESS)
    ap.add_argument("--result", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--n", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--level", default="default", help=argparse.SUPPRESS)
    ap.add_argument("--floor-fmu", help=argparse.SUPPRESS)
    ap.add_argument("--floor-kind", help=argparse.SUPPRESS)
    ap.add_argument("--logging-on", type=lambda s: s == "True", default=False, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)

    if a.case:
        a.result.write_text(json.dumps(CASES[a.case](a)))
        return 0

    if a.smoke:
        a.n, a.repeat = 20, 1
    else:
        a.n = max(1, round(a.seconds / a.step))
    for need in (a.ssp, a.fmu_dir / "EhaController.fmu", a.fmu_dir / "EhaDemand.fmu"):
        if not need.is_file():
            print(f"{need} not found: build it with `cargo run --release -p eha-packager`", file=sys.stderr)
            return 1

    with tempfile.TemporaryDirectory() as tmp:
        floor, kind, floor_text = floor_fmu(a, Path(tmp))
        results = {}
        for level in ("default", "error"):
            results[f"libcosim-ssp-{level}"] = run_case("libcosim-ssp", a, level=level)
            results[f"libcosim-floor-{level}"] = run_case(
                "libcosim-floor", a, level=level, floor_fmu=floor, floor_kind=kind)
        for on in (False, True):
            results[f"fmpy-controller-loggingOn-{str(on).lower()}"] = run_case(
                "fmpy-controller", a, logging_on=on)
        try:
            import OMSimulator  # noqa: F401

            results["omsimulator-ssp"] = run_case("omsimulator-ssp", a)
        except ImportError as e:
            results["omsimulator-ssp"] = {"error": f"not available: {e} (pip install OMSimulator)"}

    report = {
        "ssp": str(a.ssp), "fmu_dir": str(a.fmu_dir), "step": a.step, "steps": a.n, "repeat": a.repeat,
        "floor": floor_text, "results": results,
    }
    us = {k: r.get("us_per_step") for k, r in results.items()}
    for level in ("default", "error"):
        s, f = us[f"libcosim-ssp-{level}"], us[f"libcosim-floor-{level}"]
        if s and f:
            report[f"libcosim_ratio_{level}"] = s / f
    print(f"SSP {a.ssp.name}, step {a.step:g} s, {a.n} steps per run, best of {a.repeat}; floor: {floor_text}")
    for k, r in results.items():
        if "us_per_step" in r:
            ratio = ""
            if k.startswith("libcosim-ssp-"):
                level = k.rsplit("-", 1)[1]
                if f"libcosim_ratio_{level}" in report:
                    ratio = f"   {report[f'libcosim_ratio_{level}']:.2f} x the floor"
            print(f"  {k:34s} {r['us_per_step']:8.2f} us per step{ratio}")
        else:
            print(f"  {k:34s} {r['error']}")
    if a.json:
        a.json.write_text(json.dumps(report, indent=2) + "\n")
    # The engines must run; OMSimulator is optional.
    failed = [k for k, r in results.items() if "error" in r and not k.startswith("omsimulator")]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
