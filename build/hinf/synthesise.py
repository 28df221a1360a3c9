"""Mixed-sensitivity H-infinity synthesis of the robust baseline.

The paper's eq. (49) is an SDP on an augmented plant whose matrices and weights it does not print,
so this is a new H-infinity design on the same structure: one linear output-feedback controller per
actuator, u = K(s)*(y_d - y) with the error in millimetres, reduced to fourth order (eq. 50). Run

    bash build/main.sh hinf [--mass M] [--bandwidth W] [--json]

(which creates target/hinf-venv from build/hinf/requirements.txt: python-control and slycot) and paste
the printed coefficients into HinfGains::synthesised() (src/control/hinf.rs);
tests/python/test_hinf_synthesis.py checks that the committed controller is this script's.

Plant (Table 1, linearised at p_L = 0, one actuator): valve lag K_sv/(T_sv s + 1), orifice gain
K_q = k_q sqrt(p_s), compliance 4 beta/V_t, leakage C_tl, piston A_p, damping b, moving mass m:

    y/u = K_sv K_q A_p c / ((T_sv s + 1) s (m s^2 + (b + m c C_tl) s + c (A_p^2 + b C_tl)))

Weights: W1 = (s/M + wb)/(s + wb A) on S (integral action, bandwidth wb), W2 constant on K S
(voltage per mm of error at high frequency), W3 = (s + wt/MT)/(AT s + wt) on T (roll-off for the
mass range, the coupled arm reflects 30...960 kg onto the rods).

What the computation determines, and what it does not (measured by forcing OpenBLAS onto other
kernels, OPENBLAS_CORETYPE=Haswell / Sandybridge / Prescott, on one machine):

* well determined: the optimal gamma of the gamma iteration (11 digits alike), and the full-order
  controller's frequency response from 0.01 rad/s up (agrees to ~1e-6);
* ill determined: the controller's slowest zero, ~1e-3 rad/s, which cancels the plant's integrator
  shifted to -1e-3 rad/s for the synthesis: it moves by +-5 % with rounding, and with it the DC
  gain. It acts on time scales above ~100 s only, far slower than any run here.

So the reduced controller's gain is matched to the full one's at NORMALISATION_FREQUENCY (1 rad/s,
inside the well-determined band) instead of at DC: a DC match carried the slow zero's rounding into
the whole controller's gain (n0 moved 8 % across BLAS kernels). The coefficients n4/d4, which set
the DC gain, stay as ill determined as that zero; the test compares frequency responses over the
band that matters (BAND), not digits.
"""
import argparse
import json
import math

import control as ct
import numpy as np

# Table 1 (src/params.rs HydraulicParams::default)
PS = 40e5
AP = 4.91e-4
VT = 8.74e-5
BETA = 7e8
CTL = 2.5e-11
B = 2200.0
KSV = 5e-4
TSV = 0.010
KQ = 0.62 * 0.024 / 850.0  # C_d w / rho (`eha::readings`, reading 1: k_q = 1.7506e-5)

#: Where the reduced controller's gain is matched to the full-order one (rad/s): above the
#: ill-determined slow zero, below the loop's crossover (27-65 rad/s over the mass range).
NORMALISATION_FREQUENCY = 1.0
#: The band over which the controller matters (rad/s): from a 10 s run's slowest content to the
#: Nyquist frequency of the 1 kHz sampling (3142 rad/s), with a decade of margin above.
BAND = (0.1, 1e4)
#: The moving masses the design is checked on (kg): Table 2's lumped masses, the design mass, and
#: the coupled arm's reflected range.
CHECK_MASSES = (1.5, 3.35, 30.0, 300.0, 960.0)


def plant(mass, integrator_shift=0.0):
    """Voltage (V) to position (mm); `integrator_shift` (rad/s) moves the integrator off the imaginary
    axis for the synthesis (the standard H-infinity problem has no poles there)."""
    c = 4 * BETA / VT
    kq = KQ * math.sqrt(PS)
    num = [1e3 * KSV * kq * AP * c]
    den = np.polymul([TSV, 1.0], np.polymul([1.0, integrator_shift], [mass, B + mass * c * CTL, c * (AP**2 + B * CTL)]))
    return ct.tf(num, den)


def weights(a):
    """W1 on S, W2 on K S, W3 on T (see the module docs)."""
    wb, m1, a1 = a.bandwidth, 2.0, 1e-4
    w1 = ct.tf([1 / m1, wb], [1, wb * a1])
    w2 = ct.tf([a.control_weight], [1])
    wt = a.t_bandwidth
    w3 = ct.tf([1, wt / 2.0], [a.t_roll, wt])
    return w1, w2, w3


def design_plant(a):
    """The synthesis model: the plant at the design mass with the integrator shifted, fourth order."""
    return ct.balred(ct.ss(plant(a.mass, 1e-3)), 4, method="truncate")


def reduce(k, order, fast):
    """The controller without its modes faster than `fast` (rad/s) (the weights' near-improper
    asymptotes put a pole at ~3e10 rad/s, which a 10 kHz Tustin map would put at z = -1),
    balanced-truncated to at most `order` states, its gain matched to the full controller's at
    NORMALISATION_FREQUENCY (see the module docs for why not at DC)."""
    z, p = ct.zeros(k), ct.poles(k)
    keep_p = [x for x in p if abs(x) < fast]
    keep_z = [x for x in z if abs(x) < fast]
    num = np.real(np.poly(keep_z)) if keep_z else np.array([1.0])
    den = np.real(np.poly(keep_p))
    slow = ct.tf(num, den)
    if len(keep_p) > order:
        slow = ct.tf(ct.balred(ct.ss(slow), order, method="matchdc"))
    s0 = 1j * NORMALISATION_FREQUENCY
    return slow * abs(ct.evalfr(k, s0) / ct.evalfr(slow, s0))


def coefficients(k):
    """eq. (50) in the adopted ascending reading: n0, d0 multiply s^4 ... n4, d4 multiply s^0, d0 = 1."""
    tf = ct.tf(k)
    num = np.array(tf.num[0][0], dtype=float)
    den = np.array(tf.den[0][0], dtype=float)
    num = np.concatenate([np.zeros(5 - len(num)), num])
    den = np.concatenate([np.zeros(5 - len(den)), den])
    scale = den[np.nonzero(den)[0][0]]
    return list(num / scale), list(den / scale)


def weighted_norm(k, g, w1, w2, w3, points=3000):
    """sup over a log grid (1e-3 ... 1e6 rad/s) of |[W1 S; W2 K S; W3 T]|: the H-infinity cost of
    controller `k` on the design problem (a grid, not the Hamiltonian bisection, so that a reduced
    controller is measured the same way as the full one)."""
    w = np.logspace(-3, 6, points)
    s = 1j * w
    kk, gg = (np.array([ct.evalfr(x, si) for si in s]) for x in (k, g))
    loop = gg * kk
    sens = 1 / (1 + loop)
    rows = [np.array([ct.evalfr(x, si) for si in s]) for x in (w1, w2, w3)]
    cost = np.sqrt(np.abs(rows[0] * sens) ** 2 + np.abs(rows[1] * kk * sens) ** 2 + np.abs(rows[2] * loop * sens) ** 2)
    return float(cost.max())


def evaluate(num, den, a):
    """What the design guarantees for the controller num/den (ascending reading, V/mm): closed-loop
    stability and margins on CHECK_MASSES, and its weighted H-infinity cost on the design problem."""
    k = ct.tf(num, den)
    g = design_plant(a)
    checks = []
    for mass in CHECK_MASSES:
        loop = k * plant(mass)
        gm, pm, _, _, wp, _ = ct.stability_margins(loop)
        poles = ct.poles(ct.feedback(loop, 1))
        checks.append({
            "mass": mass,
            "stable": bool(all(p.real < 0 for p in poles)),
            "crossover": float(wp),
            "phase_margin": float(pm),
            "gain_margin_db": float(20 * math.log10(gm)) if gm and gm < 1e9 else None,
        })
    return {"masses": checks, "weighted_norm": weighted_norm(k, g, *weights(a))}


def synthesise(a):
    """The mixed-sensitivity controller: (optimal gamma, full order, reduced controller)."""
    k, _, info = ct.mixsyn(design_plant(a), *weights(a))
    return float(info[0]), k.nstates, reduce(k, a.order, a.fast)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mass", type=float, default=30.0, help="design moving mass (kg)")
    ap.add_argument("--bandwidth", type=float, default=40.0, help="wb of W1 (rad/s)")
    ap.add_argument("--control-weight", type=float, default=0.05, help="W2 (mm/V)")
    ap.add_argument("--t-roll", type=float, default=0.5, help="high-frequency asymptote 1/AT of W3")
    ap.add_argument("--order", type=int, default=4, help="reduced order (at most 4)")
    ap.add_argument("--fast", type=float, default=1e5, help="modes faster than this (rad/s) are dropped")
    ap.add_argument("--t-bandwidth", type=float, default=400.0, help="wt of W3 (rad/s)")
    ap.add_argument("--json", action="store_true", help="print one JSON document instead of the text report")
    ap.add_argument("--evaluate", metavar="N0,...,N4,D0,...,D4",
                    help="also evaluate these coefficients (e.g. the committed ones) on the same design problem")
    a = ap.parse_args()
    gamma, full_order, kr = synthesise(a)
    num, den = coefficients(kr)
    report = {
        "gamma_optimal": gamma,
        "full_order": full_order,
        "order": a.order,
        "normalisation_frequency": NORMALISATION_FREQUENCY,
        "band": list(BAND),
        "coefficients": dict(zip([f"n{k}" for k in range(5)] + [f"d{k}" for k in range(5)], num + den)),
        "synthesised": evaluate(num, den, a),
    }
    if a.evaluate:
        c = [float(x) for x in a.evaluate.split(",")]
        if len(c) != 10:
            ap.error("--evaluate needs 10 comma-separated coefficients n0..n4,d0..d4")
        report["evaluated"] = evaluate(c[:5], c[5:], a)
    if a.json:
        print(json.dumps(report, indent=1))
        return
    print(f"gamma = {gamma:.6f} (optimal, full order {full_order}); reduced to {a.order}: weighted cost "
          f"{report['synthesised']['weighted_norm']:.6f}")
    for m in report["synthesised"]["masses"]:
        gm = m["gain_margin_db"]
        print(f"  m = {m['mass']:6.1f} kg: stable {m['stable']}, crossover {m['crossover']:.1f} rad/s, "
              f"phase margin {m['phase_margin']:.1f} deg, gain margin {gm if gm is not None else float('inf'):.1f} dB")
    for name, value in report["coefficients"].items():
        print(f"{name}: {value:.10e},")


if __name__ == "__main__":
    main()
