"""Where the valve noise enters (issue 19, item 2): the bench preset's valve activity with the
sensor noise on each channel alone and with the law's paths changed, measured by the native lab.

Every row is one ``eha-robustness`` run: CDOB, bench preset, case 2, the nominal plant, realistic
sensing (1 µm RMS position noise then 1 µm quantisation, 0.05 bar RMS pressure noise, velocity
estimated), 10 s at 10 kHz and 1 kHz, metrics over t ∈ [1, 10] s; ``--noise`` keeps the noise on the
listed channels only (an off channel still draws its number, so the others see the same noise),
``--set`` changes one FMU parameter over the preset. Diagnosis only: no default changes.

Usage: ``python -m eha_validation.noise_paths [--exe PATH] [--dir target/robustness/noise_paths]``
runs the settings (building the binary with cargo unless ``--exe`` is given) and writes
``DIR/report.md`` (also printed); ``--render`` only renders from the runs already in DIR.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
from pathlib import Path

#: (name, what, eha-robustness arguments). The bench preset's values these change: velocity
#: estimator 400 rad/s with at least 5 sampling periods (200 rad/s at 1 kHz), DSC time constant
#: 1 ms with at least 2 periods (2 ms at 1 kHz), pressure and spool observers 200 / 300 1/s,
#: Kd = [300 30; −30 300] 1/s, k_1 = 80, 80, 150, 900 1/s (k_14 500 at 1 kHz). Not here: settings
#: that break the loop (e.g. arm_inertia_fraction = 0 runs into the end stops), whose rail time is
#: the loop's, not the noise's.
SETTINGS: list[tuple[str, str, list[str]]] = [
    ("all", "realistic sensing, every channel (the bench rows)", []),
    ("exact", "exact sensing, measured velocity", ["--sensing", "exact"]),
    ("none", "no noise, velocity estimated", ["--noise", "none"]),
    ("positions", "noise on y1, y2 only", ["--noise", "y1,y2"]),
    ("pressures", "noise on pL1, pL2 only", ["--noise", "pL1,pL2"]),
    ("act1", "noise on actuator 1 (y1, pL1) only", ["--noise", "y1,pL1"]),
    ("act2", "noise on actuator 2 (y2, pL2) only", ["--noise", "y2,pL2"]),
    ("y1", "noise on y1 only", ["--noise", "y1"]),
    ("pL1", "noise on pL1 only", ["--noise", "pL1"]),
    ("y2", "noise on y2 only", ["--noise", "y2"]),
    ("pL2", "noise on pL2 only", ["--noise", "pL2"]),
    ("vbw_half", "velocity estimator bandwidth 200 rad/s (10 kHz; 1 kHz capped at 200 anyway)",
     ["--set", "velocity_estimator_bandwidth=200"]),
    ("vbw_double", "velocity estimator bandwidth 800 rad/s (1 kHz still capped at 200)",
     ["--set", "velocity_estimator_bandwidth=800"]),
    ("vmin_double", "velocity estimator min periods 10 (1 kHz: 100 rad/s; 10 kHz unchanged)",
     ["--set", "velocity_estimator_min_periods=10"]),
    ("vmin_half", "velocity estimator min periods 2.5 (1 kHz: 400 rad/s; 10 kHz unchanged)",
     ["--set", "velocity_estimator_min_periods=2.5"]),
    ("vmw1", "velocity estimator model weight 1 (bench 1.6)", ["--set", "velocity_estimator_model_weight=1"]),
    ("dsc_half", "DSC time constant 0.5 ms (1 kHz: 2 periods = 2 ms govern)", ["--set", "dsc_time_constant=5e-4"]),
    ("dsc_double", "DSC time constant 2 ms", ["--set", "dsc_time_constant=2e-3"]),
    ("dscmin_double", "DSC min periods 4 (1 kHz: 4 ms; 10 kHz unchanged)", ["--set", "dsc_min_periods=4"]),
    ("po0", "pressure-stage observer off (pressure_observer_gain = 0)", ["--set", "pressure_observer_gain=0"]),
    ("so0", "spool-stage observer off (spool_observer_gain = 0)", ["--set", "spool_observer_gain=0"]),
    ("kd_half", "disturbance observer Kd halved ([150 15; −15 150])",
     ["--set", "Kd11=150,Kd12=15,Kd21=-15,Kd22=150"]),
    ("k14_half", "shoulder spool gain k_14 = 450 (10 kHz; 1 kHz capped at 500 anyway)", ["--set", "k14=450"]),
    ("k11_half", "shoulder position gain k_11 = 40 (bench 80)", ["--set", "k11=40"]),
    ("k12_half", "shoulder velocity gain k_12 = 40 (bench 80)", ["--set", "k12=40"]),
    ("oc0", "disturbance observer's arm-model coupling off (observer_coupling = 0)", ["--set", "observer_coupling=0"]),
    ("y1_vbw_half", "noise on y1 only, velocity estimator 200 rad/s",
     ["--noise", "y1", "--set", "velocity_estimator_bandwidth=200"]),
    ("y1_dsc_double", "noise on y1 only, DSC 2 ms", ["--noise", "y1", "--set", "dsc_time_constant=2e-3"]),
]
BASE = ["--samples", "0", "--only", "nominal", "--cases", "2", "--controllers", "cdob_backstepping"]


def build() -> Path:
    """Build eha-robustness (release) and return its path."""
    cmd = ["cargo", "build", "--release", "--locked", "-p", "eha-lab", "--bin", "eha-robustness", "--message-format=json-render-diagnostics"]
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)

    for line in p.stdout.splitlines():
        try:
            msg = json.loads(line)
        except json.JSONDecodeError:
            continue
        if msg.get("reason") == "compiler-artifact" and msg.get("target", {}).get("name") == "eha-robustness":
            if msg.get("executable"):
                return Path(msg["executable"])
    raise RuntimeError("cargo built no eha-robustness executable")


def command(exe: Path | str, out: Path, args: list[str], threads: int = 1) -> list[str]:
    return [str(exe), *BASE, "--threads", str(threads), "--out", str(out), *args]


def _cell(row: dict, key: str, digits: int) -> str:
    v = row.get(key, "")
    try:
        x = float(v)
    except ValueError:
        return "—"
    return f"{x:.{digits}f}" if math.isfinite(x) else "—"


def render(folder: Path) -> str:
    """The report from the runs in `folder` (one sub-folder per setting, its corners.csv)."""
    head = (
        "| setting | what | rate | u1 >50 Hz RMS (V) | u2 >50 Hz RMS (V) | u1 p-p (V) | u2 p-p (V) | "
        "rail 1 / 2 (%) | noise rail 1 / 2 (%) | max\\|e\\| 1 / 2 (mm) |"
    )
    lines = [
        "# Where the valve noise enters (issue 19, item 2)",
        "",
        __doc__.split("\n\n")[1].replace("\n", " "),
        "",
        "Columns: the valve activity of `eha_lab::valve` (each valve command through a 2nd-order Butterworth "
        "high-pass at 50 Hz, RMS and peak-to-peak; rail time, and rail time counted as noise's where the "
        "plant needs < u_max), max|e| over the window. Repeat a row: "
        f"`eha-robustness {' '.join(BASE)} --out DIR` plus its arguments.",
        "",
        head,
        "|" + "---|" * head.count(" | ") + "---|",
    ]
    for name, what, args in SETTINGS:
        path = folder / name / "corners.csv"
        if not path.is_file():
            lines.append(f"| {name} | {what} | not run |" + " |" * 7)
            continue
        with path.open(newline="") as fh:
            for r in csv.DictReader(fh):
                rate = f"{float(r['rate_Hz']) / 1000:g} kHz"
                lines.append(
                    f"| {name} | {what} (`{' '.join(args) or 'defaults'}`) | {rate} | {_cell(r, 'hf_rms1_V', 3)} | "
                    f"{_cell(r, 'hf_rms2_V', 3)} | {_cell(r, 'hf_pp1_V', 2)} | {_cell(r, 'hf_pp2_V', 2)} | "
                    f"{_cell(r, 'sat1_pct', 3)} / {_cell(r, 'sat2_pct', 3)} | "
                    f"{_cell(r, 'noise_rail1_pct', 3)} / {_cell(r, 'noise_rail2_pct', 3)} | "
                    f"{_cell(r, 'max_e1_mm', 4)} / {_cell(r, 'max_e2_mm', 4)} |"
                )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eha_validation.noise_paths", description=__doc__.split("\n\n")[0])
    ap.add_argument("--dir", type=Path, default=Path("target/robustness/noise_paths"))
    ap.add_argument("--exe", type=Path, default=None, help="eha-robustness (default: cargo build --release)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--render", action="store_true", help="only render DIR/report.md from the runs in DIR")
    a = ap.parse_args(argv)
    if not a.render:
        exe = a.exe or build()
        for name, _, args in SETTINGS:
            subprocess.run(command(exe, a.dir / name, args, a.threads), check=True, stdout=subprocess.DEVNULL)
    text = render(a.dir)
    a.dir.mkdir(parents=True, exist_ok=True)
    (a.dir / "report.md").write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
