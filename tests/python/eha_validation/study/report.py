"""The study's report: report.md (status counts, percentile table per controller and case, the
worst runs with their parameters and the command that repeats each), and the figures: the CDF of
max|e| per controller and a tornado plot of the rank correlation of max|e| with each parameter."""

from __future__ import annotations

import math
import platform
import shlex
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .. import markdown
from ..cosim import controller_label
from .worker import STATUSES

WORST = 5
WORST_PER_COMBINATION = 3  #: with several combinations, for each of the first COMBINATIONS_SHOWN
COMBINATIONS_SHOWN = 4
REASONS = 10  #: distinct reasons listed for the runs that did not finish cleanly


def max_e(r: dict) -> float:
    """The run's max|e| over both actuators (mm), NaN without metrics."""
    return max(r["max_e_mm_1"], r["max_e_mm_2"])


def percentiles(x: np.ndarray) -> tuple[float, float, float]:
    """(median, p95, worst) of the finite values; NaN when there are none."""
    x = x[np.isfinite(x)]
    if x.size == 0:
        return (math.nan,) * 3
    return float(np.median(x)), float(np.percentile(x, 95)), float(np.max(x))


def rank(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n, ties given their average rank."""
    order = np.argsort(x, kind="mergesort")
    ranks = np.empty(len(x), dtype=float)
    ranks[order] = np.arange(1, len(x) + 1)
    vals = x[order]
    i = 0
    while i < len(x):
        j = i
        while j + 1 < len(x) and vals[j + 1] == vals[i]:
            j += 1
        if j > i:
            ranks[order[i : j + 1]] = 0.5 * (i + j) + 1
        i = j + 1
    return ranks


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation of two samples (NaN if either is constant)."""
    if len(x) < 3:
        return math.nan
    rx, ry = rank(np.asarray(x, float)), rank(np.asarray(y, float))
    sx, sy = rx.std(), ry.std()
    if sx == 0 or sy == 0:
        return math.nan
    return float(np.mean((rx - rx.mean()) * (ry - ry.mean())) / (sx * sy))


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "—"
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def groups(rows: list[dict]) -> dict[tuple, list[dict]]:
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        out.setdefault((r["controller"], r["preset"], r["demand"], r["sensing"], r["control_rate_hz"]), []).append(r)
    return out


def _numeric_parameters(result) -> list[str]:
    cols = []
    for p in result.spec.parameters:
        vals = [r[p.column] for r in result.rows]
        if all(isinstance(v, float) for v in vals):
            cols.append(p.column)
    return cols


def sensitivities(result, rows: list[dict]) -> list[tuple[str, float]]:
    """(parameter column, Spearman ρ of max|e| with it) over the runs that finished, by |ρ|."""
    ok = [r for r in rows if math.isfinite(max_e(r))]
    y = np.array([max_e(r) for r in ok])
    out = []
    for c in _numeric_parameters(result):
        rho = spearman(np.array([r[c] for r in ok]), y)
        if math.isfinite(rho):
            out.append((c, rho))
    return sorted(out, key=lambda t: -abs(t[1]))


def redraw_summary(spec, rows: list[dict]) -> str:
    """One sentence on the plants drawn again (``redraw_unbuildable``), per sample, not per run."""
    per_sample = {r["index"]: r["redraws"] for r in rows}
    refused = sum(per_sample.values())
    again = sum(1 for v in per_sample.values() if v)
    worst = max(per_sample.values(), default=0)
    return (
        f"Plants: `redraw_unbuildable` — {again} of {len(per_sample)} samples were drawn again because the plant "
        f"FMU refused to build the drawn plant for its mount geometry ({refused} draws refused in all, at most "
        f"{worst} for one sample; at most {spec.max_draws} draws per sample), so the plants are uniform over the "
        "buildable part of the distributions; the `redraws` column gives each sample's count. Refusals for other "
        "reasons are rows with status fmu_error."
    )


def sensing_text(s) -> str:
    """The sensor model in words, with its levels."""
    if s.ideal:
        return f"{s.name}: exact measurements, velocity measured"
    return (
        f"{s.name}: position noise {1e6 * s.position_noise_rms:g} µm RMS, quantum {1e6 * s.position_quantum:g} µm; "
        f"pressure noise {1e-5 * s.pressure_noise_rms:g} bar RMS; "
        + ("velocity measured" if s.velocity_measured else "no velocity sensor (estimated)")
    )


def placed(p, x) -> str:
    """A drawn value with its place in the parameter's distribution (see the worst-runs table)."""
    if p.distribution == "choice" or not isinstance(x, float) or not math.isfinite(x):
        return str(x)
    a, b = p.args
    if p.distribution == "normal":
        where = f"z = {(x - a) / b:+.1f}" if b > 0 else "mean"
    elif p.distribution == "log-uniform":
        where = f"{math.log(x / a) / math.log(b / a):.2f}" if b > a else "—"
    else:
        where = f"{(x - a) / (b - a):.2f}" if b > a else "—"
    return f"{x:.4g} ({where})"


def reproduce_command(result, r: dict) -> str:
    src = result.spec.source
    return f"eha-validation study {shlex.quote(src)} --sample {r['index']} --combo {shlex.quote(r['row_id'].rsplit('#', 1)[0])}"


def write_report(result) -> Path:
    spec, rows, folder = result.spec, result.rows, result.folder
    figs = folder / "figures"
    figs.mkdir(exist_ok=True)
    cdf = cdf_figure(rows, figs / "cdf_max_e.png", spec.name)
    tornado = tornado_figure(result, figs / "tornado_max_e.png")
    counts = result.counts()
    lines = [
        f"# Robustness study `{spec.name}`",
        "",
        f"{len(rows)} runs: {spec.n} samples (seed {spec.seed}) × {len(spec.combos)} combination(s) of "
        f"controller × preset × demand × sensing × control rate; load model `{spec.load_model}`, "
        f"{spec.stop_time:g} s each, metrics over t ∈ [{spec.metric_window[0]:g}, {spec.metric_window[1]:g}] s. "
        f"Study file `{spec.source}` (fingerprint {spec.fingerprint()}). Each run is one co-simulation of "
        "EhaController.fmu and EhaArmPlant.fmu through the validation's master (Gauss-Seidel, controller "
        "first, u held over each step).",
        "",
        f"Written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {platform.node()}. "
        + (f"FMUs: {'; '.join(result.fmus)}. " if result.fmus else "")
        + f"The whole study again: `eha-validation study {shlex.quote(spec.source)} --restart`; one run alone: "
        "the command beside it under \"Worst runs\".",
        "",
        "Status: " + ", ".join(f"{k} {v}" for k, v in counts.items() if v or k == "ok") + ".",
        "",
    ]
    if spec.redraw_unbuildable:
        lines += [redraw_summary(spec, rows), ""]
    if spec.notes:
        lines += ["Notes: " + "; ".join(spec.notes) + ".", ""]
    if result.ran:
        lines += [
            f"This call ran {result.ran} run(s) in {result.wall:.0f} s on {result.workers} Dask worker(s) "
            f"({3600 * result.ran / max(result.wall, 1e-9):.0f} runs/h, {platform.node()}).",
            "",
        ]
    if result.worker_notes:
        lines += ["Workers: " + "; ".join(result.worker_notes) + ".", ""]
    conditions = [
        [f"`{c.key}`", controller_label(c.controller), c.preset, c.demand_name, sensing_text(c.sensing), f"{c.control_rate:g}"]
        for c in spec.combos
    ]
    head = ["combination", "controller", "preset", "demand", "sensing", "control rate (Hz)"]
    lines += ["## Conditions", "", markdown.table(head, conditions), ""]
    if spec.parameters:
        varied = []
        for p in spec.parameters:
            b = ", ".join(map(str, p.values)) if p.distribution == "choice" else (
                f"mean {p.args[0]:g}, std {p.args[1]:g}" if p.distribution == "normal" else f"[{p.args[0]:g}, {p.args[1]:g}]"
            )
            nominal = f"{p.nominal:g}" if p.nominal is not None else "—"
            varied.append([f"`{p.column}`", p.unit or "—", nominal, p.distribution, b])
        head = ["parameter", "unit", "nominal (FMU start)", "distribution", "bounds"]
        lines += ["## Varied parameters", "", markdown.table(head, varied), ""]
    lines += [
        "## Percentiles per controller and case",
        "",
        "Over the runs that finished (status ok or end_stop); act 1 shoulder, 2 elbow. `u >50 Hz`: the valve "
        "command through a 2nd-order Butterworth high-pass at 50 Hz (bilinear, corner prewarped, at the control "
        "rate, from t = 0) over the metrics window, RMS and peak-to-peak (`eha_validation.metrics`).",
        "",
    ]
    percentile_rows = []
    for (ctrl, preset, demand, sensing, rate), rs in groups(rows).items():
        bad = sum(1 for r in rs if r["status"] != "ok")
        for i in (1, 2):
            cells = []
            for m in ("max_e_mm", "rms_e_mm", "sat_pct", "max_u_V", "rms_obs", "u_hf_rms_V", "u_hf_pp_V"):
                cells.append(" / ".join(_fmt(v) for v in percentiles(np.array([r[f"{m}_{i}"] for r in rs]))))
            head = [controller_label(ctrl), preset, demand, sensing, f"{rate:g}", str(len(rs)), str(bad)] if i == 1 else [""] * 7
            percentile_rows.append(head + [str(i)] + cells)
    head = ["controller", "preset", "demand", "sensing", "rate (Hz)", "runs", "not ok", "act"] + [
        f"{m} median / p95 / worst ({unit})"
        for m, unit in (
            ("max|e|", "mm"),
            ("RMS e", "mm"),
            ("sat", "%"),
            ("max|u|", "V"),
            ("RMS(d̂−d)", "m/s²"),
            ("u >50 Hz RMS", "V"),
            ("u >50 Hz p-p", "V"),
        )
    ]
    lines.append(markdown.table(head, percentile_rows, escape_head=True))
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        failures = []
        reasons: dict[tuple[str, str], list[dict]] = {}
        for r in failed:
            reasons.setdefault((r["status"], r["message"]), []).append(r)
        for (status, message), rs in sorted(reasons.items(), key=lambda kv: -len(kv[1]))[:REASONS]:
            idx = sorted({r["index"] for r in rs})
            shown = ", ".join(map(str, idx[:12])) + (", …" if len(idx) > 12 else "")
            failures.append([status, str(len(rs)), shown, message.replace("|", "/"), f"`{reproduce_command(result, rs[0])}`"])
        if len(reasons) > REASONS:
            failures.append(["…", "", "", f"{len(reasons) - REASONS} more reasons in results.csv", ""])
        head = ["status", "runs", "samples", "reason", "repeat the first"]
        lines += ["", "## Runs that did not finish cleanly", "", markdown.table(head, failures)]
    finished = groups([r for r in rows if math.isfinite(max_e(r))])
    per = WORST if len(finished) == 1 else WORST_PER_COMBINATION
    lines += ["", "## Worst runs", "", f"The {per} runs with the largest max|e| over both actuators (of those that ran to "
              "the end)" + (" of each combination" if len(finished) > 1 else "") + ".", ""]
    worst = [r for rs in list(finished.values())[:COMBINATIONS_SHOWN] for r in sorted(rs, key=lambda r: -max_e(r))[:per]]
    if not worst:
        lines.append("No run ran to the end.")
    for k, r in enumerate(worst, start=1):
        lines += [
            f"{k}. **{r['row_id']}** — status {r['status']}"
            + (f" ({r['message']})" if r["message"] else "")
            + f", max|e| = {_fmt(r['max_e_mm_1'])} / {_fmt(r['max_e_mm_2'])} mm, "
            f"valve saturated {_fmt(r['sat_pct_1'])} / {_fmt(r['sat_pct_2'])} % of the time, "
            f"u above 50 Hz {_fmt(r['u_hf_rms_V_1'])} / {_fmt(r['u_hf_rms_V_2'])} V RMS"
            + (f", plant drawn after {r['redraws']} refused draw(s)" if r.get("redraws") else "")
            + f"; repeat: `{reproduce_command(result, r)}`",
        ]
    if spec.parameters and worst:
        lines += [
            "",
            "Their parameters, each with its place in the drawn distribution in parentheses (uniform: 0 at the "
            "low end, 1 at the high end; log-uniform: the same on a log scale; normal: z = (x − mean)/std):",
            "",
        ]
        placed_rows = []
        for p in spec.parameters:
            nominal = f"{p.nominal:g}" if p.nominal is not None else "—"
            placed_rows.append([f"`{p.column}`", nominal] + [placed(p, r[p.column]) for r in worst])
        head = ["parameter", "nominal"] + [f"run {k}" for k in range(1, len(worst) + 1)]
        lines.append(markdown.table(head, placed_rows))
    lines += ["", "## Figures", "", f"![CDF of max|e|](figures/{cdf.name})", ""]
    if tornado is not None:
        lines += [f"![rank correlation of max|e| with each parameter](figures/{tornado.name})", ""]
        lines += ["Rank correlation (Spearman ρ) of max|e| with each parameter, first combination:", ""]
        first = next(iter(groups(rows).values()))
        lines += [f"- `{c}`: ρ = {rho:+.2f}" for c, rho in sensitivities(result, first)]
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def cdf_figure(rows: list[dict], path: Path, name: str) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True, sharey=True)
    for (ctrl, preset, demand, sensing, rate), rs in groups(rows).items():
        for i, ax in zip((1, 2), axes, strict=True):
            x = np.sort(np.array([r[f"max_e_mm_{i}"] for r in rs], dtype=float))
            x = x[np.isfinite(x)]
            if x.size == 0:
                continue
            y = np.arange(1, x.size + 1) / len(rs)
            ax.step(x, y, where="post", label=f"{controller_label(ctrl)} ({preset}, {demand}, {sensing}, {rate:g} Hz)")
    for i, ax in zip((1, 2), axes, strict=True):
        ax.set_xscale("log")
        ax.set_xlabel(f"max |e{i}| (mm), actuator {i}")
        ax.grid(True, which="both", lw=0.4, alpha=0.5)
    axes[0].set_ylabel("fraction of runs")
    axes[1].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Study {name}: distribution of the tracking error (runs that did not finish count as above every value)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def tornado_figure(result, path: Path) -> Path | None:
    gs = groups(result.rows)
    panels = [(k, sensitivities(result, rs)) for k, rs in gs.items()]
    panels = [(k, s) for k, s in panels if s]
    if not panels:
        return None
    panels = panels[:4]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 0.35 * max(len(s) for _, s in panels) + 1.8),
                             constrained_layout=True, squeeze=False)
    for ax, ((ctrl, preset, demand, sensing, rate), sens) in zip(axes[0], panels, strict=True):
        names = [c for c, _ in sens][::-1]
        vals = [v for _, v in sens][::-1]
        ax.barh(names, vals, color=["tab:red" if v > 0 else "tab:blue" for v in vals])
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlim(-1, 1)
        ax.set_xlabel("Spearman ρ with max|e|")
        ax.set_title(f"{controller_label(ctrl)} — {preset}, {demand}, {sensing}", fontsize=9)
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(True, axis="x", lw=0.4, alpha=0.5)
    fig.suptitle(f"Study {result.spec.name}: sensitivity of max|e| to each parameter")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
