"""PNG figures in the manner of the paper's Figs. 4–9, and a per-case controller comparison.

Per run (:func:`run_figure`): (a) cylinder positions against the demands (mm), (b) tracking
errors (mm), (c) disturbance estimate d̂ against the plant's true load d = FL/m (m/s²), (d) valve
voltages (V) with the ±u_max saturation. Summary (:func:`summary_figure`): per case, the envelope
of |e| (running maximum over 50 ms blocks, log scale) for every controller and both actuators, and
max|e| over the metric window as bars.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .cosim import COL, controller_label

ACT_NAMES = {1: "shoulder (actuator 1)", 2: "elbow (actuator 2)"}
ACT_COLOR = {1: "tab:blue", 2: "tab:red"}
CTRL_COLOR = {
    "cdob_backstepping": "tab:green",
    "hdob_backstepping": "tab:olive",
    "flatness_pidob": "tab:orange",
    "robust_hinf": "tab:purple",
}
CTRL_STYLE = {"hdob_backstepping": "--"}
ENVELOPE_BLOCK_S = 0.05


def run_title(cfg, extra: str = "") -> str:
    case = cfg.demand.name.replace("case", "case ")
    return (
        f"{controller_label(cfg.controller)} — {case}, {cfg.load_model} load model, "
        f"preset {cfg.effective_preset}, h = {cfg.step * 1e3:g} ms"
        + ("" if cfg.sensing.ideal else f", {cfg.sensing.name} sensing")
        + extra
    )


DEMAND_COLOR = {1: "navy", 2: "darkred"}


def run_figure(result, path: Path, metrics=None) -> Path:
    """Write the four-panel figure of one run to `path` (PNG); `metrics` (the run's two
    :class:`~eha_validation.metrics.ActuatorMetrics`), if given, puts each valve's activity above
    50 Hz into the legend of panel (d)."""
    cfg = result.config
    rec = result.rec[:-1]
    t = result.t[:-1]
    t_from = 1.0
    win = t >= t_from
    fig, ax = plt.subplots(4, 1, figsize=(12.5, 12), sharex=True, constrained_layout=True)
    fig.suptitle(run_title(cfg), fontsize=12)

    # (a) positions: responses solid, demands dashed on top in a darker shade of the same colour.
    for i in (1, 2):
        ax[0].plot(
            t,
            1e3 * rec[:, COL[f"y{i}"]],
            color=ACT_COLOR[i],
            lw=1.6,
            alpha=0.8,
            label=f"$y_{i}$ {ACT_NAMES[i]}",
        )
        ax[0].plot(
            t,
            1e3 * rec[:, COL[f"y{i}_ref"]],
            color=DEMAND_COLOR[i],
            lw=0.9,
            ls="--",
            zorder=3,
            label=f"$y_{{{i}d}}$ demand",
        )
    stops = getattr(result, "end_stops", None)
    if stops:
        lim = max(stops)
        for s in (1, -1):
            ax[0].axhline(s * 1e3 * lim, color="0.4", lw=0.8, ls=":", label="end stops" if s > 0 else None)
        ax[0].set_ylim(-1.12e3 * lim, 1.12e3 * lim)
    ax[0].set_ylabel("position (mm)")
    ax[0].set_title("(a) cylinder positions and demands", loc="left", fontsize=10)
    ax[0].legend(loc="center left", bbox_to_anchor=(1.005, 0.5), fontsize=8)

    # (b) errors, scaled to the metric window, with its maxima.
    errs = [1e3 * (rec[:, COL[f"y{i}"]] - rec[:, COL[f"y{i}_ref"]]) for i in (1, 2)]
    for i, e in zip((1, 2), errs, strict=True):
        ax[1].plot(t, e, color=ACT_COLOR[i], lw=0.9, label=f"$e_{i} = y_{i} - y_{{{i}d}}$")
    ax[1].axvspan(t[0], min(t_from, t[-1]), color="0.9", zorder=0, label="outside metric window")
    ax[1].set_ylabel("tracking error (mm)")
    ax[1].set_title("(b) tracking errors", loc="left", fontsize=10)
    _limit_to_window(ax[1], t, errs, t_from)
    if np.any(win):
        txt = ",  ".join(
            f"max|e{i}| = {np.max(np.abs(e[win])):.3g} mm" for i, e in zip((1, 2), errs, strict=True)
        )
        ax[1].text(
            0.995,
            0.97,
            txt + f"  (t ≥ {t_from:g} s)",
            transform=ax[1].transAxes,
            ha="right",
            va="top",
            fontsize=8,
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"},
        )
    ax[1].legend(loc="center left", bbox_to_anchor=(1.005, 0.5), fontsize=8)

    # (c) disturbance: true load thick and pale, estimate thin and dashed.
    observer = cfg.has_observer
    shown = []
    for i in (1, 2):
        d = rec[:, COL[f"d{i}"]]
        ax[2].plot(
            t, d, color=ACT_COLOR[i], lw=1.8, alpha=0.45, label=f"$d_{i}$ true load $F_{{L{i}}}/m_{i}$"
        )
        shown.append(d)
        if observer:
            dh = rec[:, COL[f"d{i}_hat"]]
            ax[2].plot(t, dh, color=DEMAND_COLOR[i], lw=0.9, ls="--", label=f"$\\hat d_{i}$ estimate")
            shown.append(dh)
    ax[2].set_ylabel("disturbance (m·s$^{-2}$)")
    ax[2].set_title(
        "(c) disturbance estimate against the true load"
        if observer
        else "(c) true load (H∞ has no disturbance observer)",
        loc="left",
        fontsize=10,
    )
    _robust_limits(ax[2], [x[win] if np.any(win) else x for x in shown], shown, "m/s²")
    ax[2].legend(loc="center left", bbox_to_anchor=(1.005, 0.5), fontsize=8)

    for i in (1, 2):
        label = f"$u_{i}$"
        if metrics is not None:
            m = metrics[i - 1]
            label += f" (> 50 Hz: {m.u_hf_rms_V:.3g} V RMS, {m.u_hf_pp_V:.3g} V p-p)"
        ax[3].plot(t, rec[:, COL[f"u{i}"]], color=ACT_COLOR[i], lw=0.8, label=label)
    for s in (1, -1):
        ax[3].axhline(s * result.u_max, color="k", lw=0.8, ls=":", label="±u_max" if s > 0 else None)
    ax[3].set_ylabel("valve voltage (V)")
    ax[3].set_ylim(-1.1 * result.u_max, 1.1 * result.u_max)
    ax[3].set_title("(d) valve voltages", loc="left", fontsize=10)
    ax[3].legend(loc="center left", bbox_to_anchor=(1.005, 0.5), fontsize=8)
    ax[3].set_xlabel("time (s)")
    ax[3].set_xlim(t[0], t[-1])
    for a in ax:
        a.grid(True, lw=0.4, alpha=0.6)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _robust_limits(ax, series, full, unit: str) -> None:
    """Scale to the bulk of the signal in the metric window; what lies outside (the start-up,
    short peaks such as end-stop contacts) is clipped and noted."""
    allv = np.concatenate([np.asarray(s) for s in series])
    fullv = np.concatenate([np.asarray(s) for s in full])
    if allv.size == 0 or not np.all(np.isfinite(allv)):
        return
    lo, hi = np.percentile(allv, [0.2, 99.8])
    span = max(hi - lo, 1e-9)
    lo, hi = lo - 0.15 * span, hi + 0.15 * span
    peak = float(np.max(np.abs(fullv)))
    if fullv.min() < lo or fullv.max() > hi:
        ax.set_ylim(lo, hi)
        ax.text(
            0.995,
            0.03,
            f"clipped: short peaks up to {peak:.3g} {unit}",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=8,
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.7"},
        )


def _limit_to_window(ax, t, series, t_from: float = 1.0) -> None:
    """Scale the error axis to the metric window so the start-up transient does not hide it."""
    sel = t >= t_from
    if not np.any(sel):
        return
    m = max(float(np.max(np.abs(s[sel]))) for s in series)
    if m > 0 and math.isfinite(m):
        ax.set_ylim(-1.25 * m, 1.25 * m)


def error_envelope(result) -> tuple[np.ndarray, np.ndarray]:
    """(block-centre times, |e| block maxima of shape (blocks, 2)) over 50 ms blocks, in s and m."""
    t = result.t[:-1]
    rec = result.rec[:-1]
    per = max(1, int(round(ENVELOPE_BLOCK_S / result.config.step)))
    nb = len(t) // per
    e = np.abs(rec[: nb * per, [COL["y1"], COL["y2"]]] - rec[: nb * per, [COL["y1_ref"], COL["y2_ref"]]])
    env = e.reshape(nb, per, 2).max(axis=1)
    tc = t[: nb * per].reshape(nb, per).mean(axis=1)
    return tc, env


def summary_figure(entries: list, load_model: str, path: Path, step: float) -> Path:
    """Compare the controllers' tracking errors per case.

    `entries`: :class:`runner.RunSummary` of successful runs (envelope, metrics).
    """
    cases = sorted({e.config.demand.name for e in entries})
    fig, axes = plt.subplots(
        len(cases),
        3,
        figsize=(15, 4.4 * len(cases)),
        squeeze=False,
        constrained_layout=True,
        gridspec_kw={"width_ratios": [2, 2, 1.2]},
    )
    presets = sorted({e.config.effective_preset for e in entries})
    fig.suptitle(
        f"Tracking error by controller — {load_model} load model, preset "
        f"{'/'.join(presets)}, h = {step * 1e3:g} ms (envelope: max |e| over {ENVELOPE_BLOCK_S * 1e3:g} ms blocks)",
        fontsize=12,
    )
    for r, case in enumerate(cases):
        rows = sorted(
            (e for e in entries if e.config.demand.name == case), key=lambda e: e.config.controller
        )
        for i in (1, 2):
            a = axes[r][i - 1]
            for e in rows:
                k = e.config.controller
                a.semilogy(
                    e.envelope_t,
                    1e3 * np.maximum(e.envelope[:, i - 1], 1e-9),
                    color=CTRL_COLOR.get(k),
                    lw=1.2,
                    ls=CTRL_STYLE.get(k, "-"),
                    label=controller_label(k),
                )
            a.axvspan(0, 1.0, color="0.9", zorder=0)
            a.set_title(f"{case.replace('case', 'case ')}: |e{i}|, {ACT_NAMES[i]}", fontsize=10)
            a.set_xlabel("time (s)")
            a.set_ylabel("|tracking error| (mm)")
            a.grid(True, which="both", lw=0.4, alpha=0.5)
        a = axes[r][2]
        labels = [controller_label(e.config.controller) for e in rows]
        x = np.arange(len(rows))
        for i, off in ((1, -0.2), (2, 0.2)):
            vals = [e.metrics[i - 1].max_e_mm for e in rows]
            bars = a.bar(x + off, vals, width=0.38, color=ACT_COLOR[i], label=f"actuator {i}")
            for b, v in zip(bars, vals, strict=True):
                a.text(b.get_x() + b.get_width() / 2, v, f"{v:.3g}", ha="center", va="bottom", fontsize=7)
        a.set_yscale("log")
        a.set_xticks(x, labels, rotation=20, fontsize=8)
        a.set_ylabel("max |e| over t ∈ [1, 10] s (mm)")
        a.set_title(f"{case.replace('case', 'case ')}: max |e|", fontsize=10)
        a.grid(True, axis="y", which="both", lw=0.4, alpha=0.5)
        a.legend(fontsize=8)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
