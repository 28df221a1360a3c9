"""Mixed-sensitivity H-infinity synthesis of the robust baseline (issue 8 item 7).

The paper's eq. (49) is an SDP on an augmented plant whose matrices and weights it does not print,
so this is a new H-infinity design on the same structure: one linear output-feedback controller per
actuator, u = K(s)*(y_d - y) with the error in millimetres, reduced to fourth order (eq. 50). Run

    bash build/main.sh hinf [--mass M] [--bandwidth W]

(which creates target/hinf-venv from build/hinf/requirements.txt: python-control and slycot) and paste
the printed coefficients into HinfGains::synthesised() (src/control/hinf.rs);
tests/python/test_hinf_synthesis.py checks that the committed coefficients are the script's.

Plant (Table 1, linearised at p_L = 0, one actuator): valve lag K_sv/(T_sv s + 1), orifice gain
K_q = k_q sqrt(p_s), compliance 4 beta/V_t, leakage C_tl, piston A_p, damping b, moving mass m:

    y/u = K_sv K_q A_p c / ((T_sv s + 1) s (m s^2 + (b + m c C_tl) s + c (A_p^2 + b C_tl)))

Weights: W1 = (s/M + wb)/(s + wb A) on S (integral action, bandwidth wb), W2 constant on K S
(voltage per mm of error at high frequency), W3 = (s + wt/MT)/(AT s + wt) on T (roll-off for the
mass range, the coupled arm reflects 30...960 kg onto the rods).
"""
import argparse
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
KQ = 0.62 * 0.024 / 850.0  # C_d w / rho, `eha::readings`, reading 1 (k_q = 1.7506e-5)


def plant(mass, integrator_shift=0.0):
    """Voltage (V) to position (mm); `integrator_shift` (rad/s) moves the integrator off the imaginary
    axis for the synthesis (the standard H-infinity problem has no poles there)."""
    c = 4 * BETA / VT
    kq = KQ * math.sqrt(PS)
    num = [1e3 * KSV * kq * AP * c]
    den = np.polymul([TSV, 1.0], np.polymul([1.0, integrator_shift], [mass, B + mass * c * CTL, c * (AP**2 + B * CTL)]))
    return ct.tf(num, den)


def reduce(k, order, fast):
    """The controller without its modes faster than `fast` (rad/s), each replaced by its static gain
    (the weights' near-improper asymptotes put poles at ~1e10 rad/s, which a 10 kHz Tustin map
    would put at z = -1), then balanced-truncated with matched DC gain to at most `order` states."""
    z, p = ct.zeros(k), ct.poles(k)
    kdc = ct.dcgain(k)
    keep_p = [x for x in p if abs(x) < fast]
    keep_z = [x for x in z if abs(x) < fast]
    num = np.real(np.poly(keep_z)) if keep_z else np.array([1.0])
    den = np.real(np.poly(keep_p))
    slow = ct.tf(num, den)
    slow = slow * (kdc / ct.dcgain(slow))
    if len(keep_p) > order:
        slow = ct.balred(ct.ss(slow), order, method="matchdc")
    return slow


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mass", type=float, default=30.0, help="design moving mass (kg)")
    ap.add_argument("--bandwidth", type=float, default=40.0, help="wb of W1 (rad/s)")
    ap.add_argument("--control-weight", type=float, default=0.05, help="W2 (mm/V)")
    ap.add_argument("--t-roll", type=float, default=0.5, help="high-frequency asymptote 1/AT of W3")
    ap.add_argument("--order", type=int, default=4, help="reduced order (at most 4)")
    ap.add_argument("--fast", type=float, default=1e5, help="modes faster than this (rad/s) are dropped")
    ap.add_argument("--t-bandwidth", type=float, default=400.0, help="wt of W3 (rad/s)")
    a = ap.parse_args()
    g = ct.balred(ct.ss(plant(a.mass, 1e-3)), 4, method='truncate')
    wb, m1, a1 = a.bandwidth, 2.0, 1e-4
    w1 = ct.tf([1 / m1, wb], [1, wb * a1])
    w2 = ct.tf([a.control_weight], [1])
    wt = a.t_bandwidth
    w3 = ct.tf([1, wt / 2.0], [a.t_roll, wt])
    k, cl, info = ct.mixsyn(g, w1, w2, w3)
    gamma = info[0]
    kr = reduce(k, a.order, a.fast)
    tf = ct.tf(kr)
    num = np.array(tf.num[0][0], dtype=float)
    den = np.array(tf.den[0][0], dtype=float)
    num = np.concatenate([np.zeros(5 - len(num)), num])
    den = np.concatenate([np.zeros(5 - len(den)), den])
    scale = den[np.nonzero(den)[0][0]]
    num, den = num / scale, den / scale
    print(f"gamma = {gamma:.3f}, full order {k.nstates}, reduced to {a.order}")
    for mass in (1.5, 3.35, 30.0, 300.0, 960.0):
        loop = ct.tf(kr) * plant(mass)
        gm, pm, _, wg, wp, _ = ct.stability_margins(loop)
        poles = ct.poles(ct.feedback(loop, 1))
        print(f"  m = {mass:6.1f} kg: stable {all(p.real < 0 for p in poles)}, crossover {wp:.1f} rad/s, "
              f"phase margin {pm:.1f} deg, gain margin {20 * math.log10(gm) if gm and gm < 1e9 else float('inf'):.1f} dB")
    # eq. (50) in the adopted ascending reading: n0, d0 multiply s^4 ... n4, d4 multiply s^0.
    names = [f"n{k}" for k in range(5)] + [f"d{k}" for k in range(5)]
    for name, value in zip(names, list(num) + list(den)):
        print(f"{name}: {value:.10e},")


if __name__ == "__main__":
    main()
