//! The paper: Guo, Yin, Yu, Jiang, *Coupled-disturbance-observer-based position tracking
//! control for a cascade electro-hydraulic system*, ISA Transactions (2017). The printed
//! equations cannot all be taken literally. Each reading below was checked in simulation; the
//! code documents it where it is used and cites it as "reading N" (N the number of the heading
//! below; outside this crate, e.g. in `build/hinf/synthesise.py`, as "`eha::readings`, reading
//! N"). The numbering is stable: a new reading gets the next number.
//!
//! ## Reading 1: valve flow (eq. 2)
//!
//! `Q = k_q·x_v·sqrt(p_s − sgn(x_v)·p_L)` with `k_q = C_d·w/ρ` as printed (ρ, not √ρ): 10.5 l/min
//! at 10 V and 40 bar, realistic for the bench's FF102 valve and consistent with the paper's
//! voltages. The textbook `sqrt(2Δp/ρ)` would give ~300 l/min. Carried as a rated-flow parameter
//! (`rated_flow1` at `rated_pressure_drop1`, `rated_voltage1`; see [`crate::params`]).
//!
//! ## Reading 2: K_sv counted once
//!
//! `T_sv·ẋ_v = −x_v + K_sv·u`, x_v in metres: the valve gain appears in the valve equation and
//! nowhere else (not again in the flow law).
//!
//! ## Reading 3: the radicand
//!
//! `p_s ∓ p_L` under the square root of eq. (2) is guarded: smooth, never negative, with a finite
//! slope at zero, so that the flow stays defined if the load pressure ever reaches the supply
//! pressure.
//!
//! ## Reading 4: masses
//!
//! m_i = Table 2's link masses (3.347 kg, 1.498 kg) in eq. (2) and in the `paper` preset.
//!
//! ## Reading 5: mount geometry (not given)
//!
//! The paper gives no geometry. Adopted: a triangle mount, rod pin 40 mm and barrel pin 250 mm
//! from the joint, perpendicular at mid-stroke (moment arm 40 mm there); the dead points sit at
//! ±40 mm (the bench cylinders' 80 mm stroke), 8 mm beyond the ±32 mm end stops; between the stops
//! the moment arm stays within 22.6…39.9 mm and the joint sweeps ~93°
//! (`src/arm_model/geometry.rs`). A 35 mm rod pin (perpendicular at mid-stroke) would put the
//! lower dead point *at* a ±32 mm stop. The absolute load levels depend on this choice; the
//! case-1 loads match the paper's levels (d ≲ 200 m/s², p_L < 14 bar; checked by
//! `tests/physics.rs`).
//!
//! ## Reading 6: load models
//!
//! `paper` applies the arm's Lagrange loads on the *demanded* motion as an external force on the
//! lumped mass, which is what the paper's results are consistent with; `coupled` (the plant's
//! default) is exact: `(m_rod·I + R⁻¹·M(θ)·R⁻¹)·ÿ = F_net − R⁻¹·(C·θ̇ + G − M·R⁻¹·Ṙ·θ̇)`. Both
//! report `F_L,i := A_p·p_L − K·y − b·v + F_stop − m_i·a_i`, so d = F_L/m_i means the same in
//! both.
//!
//! ## Reading 7: CDOB sign (eq. 3/46)
//!
//! `d̂ = Kd·(x̂₂ − x₂)`. The printed minus sign gives an unstable observer; this sign gives the
//! paper's own error equation (8).
//!
//! ## Reading 8: backstepping units (eq. 17)
//!
//! The design is scale-dependent and bang-bang in SI. It is written in scaled coordinates —
//! position in m, pressure in MPa, spool in volt-equivalent units `x_v/K_sv` (so g_i3 = 1/T_sv) —
//! where the paper's gains (5000, 500, 50, 10) place the nominal error dynamics at about −5000,
//! −455 and −30 ± 560j rad/s, realisable at 10 kHz (`src/control/backstepping.rs`).
//! `tanh(k·x_i4)` (Remark 3) with k = 10 /V on the volt-equivalent spool.
//!
//! ## Reading 9: flatness controller (eq. 53)
//!
//! `b·k1v` instead of the printed `b·k1` in the e_i1 coefficient; the error dynamics are then
//! exactly s³ + (k1v + k2)s² + (k1 + k2·k1v)s + k0 (a test checks it to 1e-9 m; the printed
//! coefficient deviates by more than 0.1 mm; `src/control/flatness.rs`). PIDOB sign as for the
//! CDOB (reading 7).
//!
//! ## Reading 10: H∞ controller (eq. 50)
//!
//! Coefficient lists in ascending powers (n4, d4 with s⁰ … n0, d0 with s⁴) and the error in
//! millimetres. Read as printed, the loop has a closed-loop pole at +0.5…+0.9 rad/s; in m or cm
//! it hardly tracks. Tustin-discretised in a well-conditioned cascade state space; the discrete
//! frequency response matches the continuous one within 0.7 % and 0.12° up to 0.1·Nyquist at
//! 1 kHz and 10 kHz (`tests/hinf.rs`). The `paper` preset keeps these printed coefficients; the
//! `coupled_arm` and `bench` presets use a mixed-sensitivity synthesis of the same structure
//! (`HinfGains::synthesised()`, `build/hinf/synthesise.py`), because the weights and augmented
//! plant of the SDP (49) are not given and it cannot be re-solved as the paper's.
//!
//! ## Reading 11: virtual-control derivatives (Remark 4)
//!
//! Backward difference or dynamic surface control (first-order filters), selectable
//! (`derivative_method`); α̇_i1 is exact from the demand's derivatives.
//!
//! ## Not a reading: the `coupled_arm` preset
//!
//! The design for the physical arm with perfect sensors (the `bench` preset, the FMU's default,
//! is the same design tuned for a real rig: [`crate::control::bench`]). The controllers' and the
//! observer's model mass is the equivalent mass `m_rod,i + [R⁻¹·M(θ)·R⁻¹]_ii`, evaluated from the
//! measured positions at every sample by the plant's own arm model ([`crate::arm_model`]) with the
//! controller's nominal parameters ([`crate::control::equivalent_mass`]), so the observer is left
//! with gravity, Coriolis, the off-diagonal coupling and model error. Its gains are far below the
//! paper's (k_i = 120, 120, 150, 150; Kd = [300 30; −30 300]; DSC 5 ms) because
//! (m_i/A_p)·k_i1·k_i2 is the position-to-pressure stiffness of the design, and the reflected mass
//! is hundreds of kilograms instead of the lumped few. Flatness + PIDOB keeps the paper's gains
//! but designs with the same equivalent mass; `FlatnessGains::coupled_arm()` (triple pole at
//! 80 rad/s), the tuning that survives sensor noise, is also the `bench` preset's flatness tuning.
//! H∞ uses the synthesised coefficients (reading 10).
