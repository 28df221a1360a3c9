"""The distribution of max|e| over the Monte Carlo plants of ``eha-robustness``, per controller.

Reads ``montecarlo.csv`` (written by the native binary ``eha-robustness``: one row per controller,
case, rate and plant; ``max_e1_mm``/``max_e2_mm`` over t ∈ [1, 10] s, ``status``) and draws, per
case and control rate, the empirical cumulative distribution of max|e| (the larger of the two
actuators, mm, log scale) for every controller, with the issue-8 targets for CDOB (95th percentile
≤ 0.2 mm, worst ≤ 0.5 mm) as reference lines. A plant whose run failed or went unstable counts at
the right edge of the axis (it has no finite max|e| worth plotting). Where the CSV has the
``feasible`` column (the true plant can follow the demand within the valve's 10 V, from its
inverse dynamics), each controller also gets a dashed curve over the feasible plants only. Where it
has the capacity bound (``bound_max_e1_mm``/``bound_max_e2_mm``: the least max|e| the valve's limit
forces on any controller without preview of the demand, the same for every controller), the bound's
distribution over the plants is drawn in black: where it lies right of a target, no controller meets it.

Usage: ``python -m eha_validation.robustness_plot [--csv target/robustness/montecarlo.csv]
[--out target/robustness/montecarlo_max_error.png]``.
"""

from __future__ import annotations

import argparse
import csv
import math
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .cosim import controller_label
from .plots import CTRL_COLOR

P95_TARGET_MM = 0.2
WORST_TARGET_MM = 0.5
FEASIBLE_SUFFIX = ", feasible plants"
BOUND = "capacity bound (any controller without preview)"


def load(path: Path) -> dict[tuple[str, float], dict[str, list[float]]]:
    """{(case, rate_Hz): {controller: [max|e| per plant (mm), inf for a failed run]}}."""
    out: dict[tuple[str, float], dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    bounds: dict[tuple[str, float], dict[str, float]] = defaultdict(dict)  # per plant, once
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            try:
                e = max(float(row["max_e1_mm"]), float(row["max_e2_mm"]))
            except ValueError:
                e = math.inf
            key = (row["case"], float(row["rate_Hz"]))
            out[key][row["controller"]].append(e)
            if row.get("feasible") == "true":
                out[key][row["controller"] + FEASIBLE_SUFFIX].append(e)
            try:
                bounds[key][row["label"]] = max(float(row["bound_max_e1_mm"]), float(row["bound_max_e2_mm"]))
            except (KeyError, ValueError):
                pass
    for key, per_plant in bounds.items():
        out[key][BOUND] = list(per_plant.values())
    return out


def figure(data: dict[tuple[str, float], dict[str, list[float]]], out: Path) -> Path:
    """One panel per (case, rate): ECDF of max|e| per controller. Returns the written path."""
    keys = sorted(data, key=lambda k: (k[0], -k[1]))
    if not keys:
        raise ValueError("no Monte Carlo rows")
    fig, axes = plt.subplots(1, len(keys), figsize=(6.0 * len(keys), 4.2), squeeze=False)
    finite = [e for k in keys for v in data[k].values() for e in v if math.isfinite(e) and e > 0]
    lo = max(min(finite, default=1e-3) / 1.5, 1e-4)
    hi = max(max(finite, default=1.0) * 1.5, 2 * WORST_TARGET_MM)
    for ax, key in zip(axes[0], keys):
        for ctrl, values in sorted(data[key].items()):
            v = np.sort(np.minimum(np.asarray(values, dtype=float), hi))
            n = len(v)
            p95 = v[max(math.ceil(0.95 * n), 1) - 1]
            base = ctrl.removesuffix(FEASIBLE_SUFFIX)
            bound = ctrl == BOUND
            ax.step(
                np.maximum(v, lo) if bound else v,  # a bound of 0 (feasible plant) at the left edge
                np.arange(1, n + 1) / n,
                where="post",
                color="k" if bound else CTRL_COLOR.get(base),
                lw=2.0 if bound else 1.5,
                ls="--" if base != ctrl else "-",
                label=f"{controller_label(base)}{ctrl[len(base):]}: p95 {p95:.3g} mm, worst {v[-1]:.3g} mm (n = {n})",
            )
        ax.axvline(P95_TARGET_MM, color="k", ls="--", lw=0.8, label=f"target p95 ≤ {P95_TARGET_MM} mm")
        ax.axvline(WORST_TARGET_MM, color="k", ls=":", lw=0.8, label=f"target worst ≤ {WORST_TARGET_MM} mm")
        ax.axhline(0.95, color="0.6", lw=0.6)
        ax.set_xscale("log")
        ax.set_xlim(lo, hi)
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("max|e| over t ∈ [1, 10] s, worse actuator (mm)")
        ax.set_ylabel("share of Monte Carlo plants")
        ax.set_title(f"{key[0].replace('case', 'case ')}, {key[1] / 1000:g} kHz, bench preset, realistic sensing")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.suptitle("Distribution of max|e| over the Monte Carlo plants (eha-robustness)")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--csv", type=Path, default=Path("target/robustness/montecarlo.csv"))
    p.add_argument("--out", type=Path, default=Path("target/robustness/montecarlo_max_error.png"))
    a = p.parse_args(argv)
    path = figure(load(a.csv), a.out)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
