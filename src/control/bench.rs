//! The `bench` preset: the gains for a real rig (the controller FMU's default).
//!
//! # Which preset for what
//!
//! * `bench` (the default): a real rig — position and load-pressure sensors with noise and
//!   quantisation, no velocity sensor, a plant that is not the nominal one.
//! * `coupled_arm`: the same equivalent-mass design for perfect sensors (a simulation against
//!   this project's own plant); more accurate there, but it differentiates and feeds back the
//!   raw measurements, so with noisy sensors it saturates. It is the accuracy reference of the
//!   validation table (see [`crate::readings`], the `coupled_arm` preset).
//! * `paper`: the paper's gains and lumped masses, for the paper's load model only.
//!
//! # What a rig is assumed to have
//!
//! The sensor model the preset is designed and checked against (`SensorNoise` of the native lab,
//! the validation's `--sensing realistic`): Gaussian noise of 1 µm RMS on each position, then
//! quantisation to 1 µm; 0.05 bar RMS on each load pressure; the spool positions (the
//! backstepping laws read the `xv` inputs); no velocity. And a valve whose rated flow covers the
//! demand on the rig's real plant: where the plant needs more than the valve's voltage no
//! controller without preview follows the demand (`eha::plant::inverse` gives the voltage a plant
//! needs, the capacity bound of the native lab's robustness module the error that forces).
//!
//! # Why each choice
//!
//! The `coupled_arm` design (equivalent mass from the measured positions, Table 1 hydraulics),
//! with every setting chosen for noisy sensors and an uncertain plant:
//!
//! * **Velocity estimated** (`velocity_source = estimated`) by the model-aided tracking observer
//!   of [`super::velocity_estimator`]: differentiating a 1 µm-quantised position gives no usable
//!   velocity. Its bandwidth [`VELOCITY_BANDWIDTH`] is a compromise: its lag sits inside the
//!   pressure–spool loop (too slow limit-cycles on slow valves), its noise reaches the valve (too
//!   fast saturates). The bandwidth is capped in sampling periods ([`VELOCITY_MIN_PERIODS`]) so
//!   that the same preset serves 10 kHz and 1 kHz, and its model assumes a mass *lighter* than
//!   the design mass ([`VELOCITY_MODEL_WEIGHT`]): an estimator that assumes too much mass
//!   under-reports the fast hydraulic mode and takes the damping of the velocity feedback away on
//!   light plants, while one that assumes too little over-reports it, which is benign. A rig with
//!   a velocity signal can select `velocity_source = measured`.
//! * **Dynamic surface control** for the virtual-control derivatives (`derivative_method = dsc`,
//!   1 ms, never under two sampling periods: [`DSC_MIN_PERIODS`]) instead of the one-sample
//!   difference, which differentiates the position noise twice and turns micrometres into volts.
//! * **Lower position and velocity gains** than `coupled_arm` (k_i1 = k_i2 = 80 1/s against
//!   120): (m_i/A_p)·k_i1·k_i2 is the design's position-to-pressure stiffness, and with a few
//!   hundred kilograms of reflected mass 1 µm of noise must not become tenths of a bar. A stiffer
//!   shoulder spool loop (k_14, [`BACKSTEPPING_GAINS`]), because a valve slower than modelled
//!   weakens exactly that loop; capped in sampling periods ([`SPOOL_GAIN_MIN_PERIODS`]) because
//!   at 1 kHz the uncapped gain limit-cycles on a valve faster than modelled.
//! * **Two stage observers** in the backstepping cascade ([`PRESSURE_OBSERVER_GAIN`],
//!   [`SPOOL_OBSERVER_GAIN`]), the stage-3 and stage-4 analogues of the paper's disturbance
//!   observer: flow gain, leakage, bulk modulus and supply pressure errors show up in the
//!   load-pressure equation (16), not in the mechanical disturbance the CDOB sees, and valve gain
//!   and time-constant errors in the valve equation. The spool observer is fed the voltage
//!   actually applied (after saturation), so it cannot wind up. Theorem 2 does not cover them;
//!   their error enters the cascade like the CDOB's, as a bounded input.
//! * **The disturbance observer on the nominal arm model** ([`OBSERVER_ARM_MODEL`]: the 2×2 reflected
//!   inertia and the arm's gravity, Coriolis and centrifugal forces): what the decoupled observer
//!   must otherwise track is dominated by those posture-dependent loads, and under noise its
//!   bandwidth is limited, so modelling them leaves it only the model error. The observer's cross
//!   gain alone, or the off-diagonal inertia alone, does not help (`eha-observer`). The observer
//!   gains Kd satisfy Theorem 2 ([`super::theorem2`]; the FMU warns at initialisation otherwise).
//! * **Start-up ramp-in** ([`STARTUP_RAMP_TIME`]): the demand is blended in from the measured
//!   start position by a quintic smoothstep with exact derivatives, so that the first second
//!   never asks for a velocity step (the paper's case 2 starts at a non-zero velocity); the
//!   blend lies between the start position and the demand, so no demand inside the stroke is
//!   overshot towards the end stops.
//! * **No wind-up at the voltage limit**: the backstepping law has no integrator of the tracking
//!   error; its only integral action is the observers, which integrate the residual of measured
//!   signals against the model with the applied voltage, and so see what the saturated valve
//!   really did. The flatness law's error integral stops integrating while the valve is saturated
//!   in the direction the integral pushes (conditional integration, see [`super::flatness`]).
//! * **Saturation recovery** ([`super::saturation_recovery`], CDOB/HDOB only): where the plant
//!   needs more than the valve gives, the law would see the whole lag as error and ask it back on
//!   top of the demand's velocity, leaving no authority to brake at the demand's next turn. The
//!   governor takes the lag the valve cannot close out of the error and returns it without
//!   overshoot. Its delay ignores rail touches of sensor noise, so feasible plants run as without
//!   it. Off for flatness + PIDOB, whose error integral and open-loop valve inversion do not take
//!   the offset reference.
//! * **Flatness + PIDOB** (the `coupled_arm` design of [`FlatnessGains`](super::flatness::FlatnessGains)): the paper's law with other numbers, no spool
//!   feedback added. It inverts the valve open-loop, so on a valve faster than modelled its
//!   pressure loop over-shoots the cancellation: a stiffer pressure gain
//!   ([`FLATNESS_PRESSURE_GAIN`]) holds the pressure against that residual, and a slower velocity
//!   estimate ([`FLATNESS_VELOCITY_BANDWIDTH`]) keeps the estimate's noise off the rail.
//!
//! Every value is an FMU parameter and can be overridden. The envelope the preset is checked on,
//! and every measured number, are in the reports of the native lab (`eha-robustness`:
//! `target/robustness/report.md`; `eha-observer`: `target/observer/observer.md`) and of the
//! validation (`target/validation/results.md`, the bench rows), all written by `build/main.sh`.
//! The constants below say what was measured when each was chosen.

/// Bandwidth of the model-aided velocity estimator (rad/s) at 10 kHz (capped at 1 kHz, see
/// [`VELOCITY_MIN_PERIODS`]). 400 rather than 300: the estimator's lag sits inside the
/// pressure–spool loop, and on plants with a slower valve and less leakage than modelled
/// (T_sv × 1.5…2, C_tl × 0.7…0.9) 300 rad/s left that loop linearly unstable — a 50 Hz limit
/// cycle on the valve rail, 20–50 % of the time saturated on plants that need only 6–8 V
/// (with the measured velocity, or no sensor noise and 1000 rad/s, the same plants do not
/// saturate at all). Higher bandwidths pass more position noise: 600 rad/s saturates the
/// nominal plant 0.4 % of the time in case 2.
pub const VELOCITY_BANDWIDTH: f64 = 400.0;

/// Smallest pole time constant of the velocity estimator in sampling periods: it runs at
/// min([`VELOCITY_BANDWIDTH`], 1/(n·h)), i.e. 300 rad/s at 10 kHz and 200 rad/s at 1 kHz. At
/// 1 kHz, 300 rad/s passed √10 times the 10 kHz velocity noise (≈ 1.3·σ_y·√(ω³·h)) into the
/// law, whose valve command then rode 1.4 V above the 8.6 V the plant needs and saturated
/// 1.76 % of the time in case 2 (nominal plant; with exact sensors it peaks at the required
/// 8.60 V), against 0.1 % with the cap. Measured with `eha-robustness --only nominal`.
pub const VELOCITY_MIN_PERIODS: f64 = 5.0;

/// Weight of the model acceleration in the velocity estimator (`velocity_estimator_model_weight`):
/// the estimator assumes the mass m/1.6, m the design (equivalent) mass.
///
/// Why (the limit cycle of issue 8 on feasible plants): the model-aided estimator integrates
/// A_p·p_L/m, so at the frequency of the hydraulic mode it reports the velocity times
/// m_true/m_est, and the chain of [`VELOCITY_BANDWIDTH`] corrects the rest with a lag. On a plant
/// lighter than the model (rod-pin radius +2…5 mm, a light payload: 14 of the 15 plants that
/// chattered at 10 kHz; m_true/m over the case-2 cycle down to 0.58 on mc63) the estimate
/// under-reports the ~60 Hz pressure–velocity oscillation, the velocity feedback that damps it
/// goes, and the sampled loop linearised along the noise-free run has a mode at 55–62 Hz growing
/// at up to +42 1/s near y1 = +28 mm (nominal plant: every mode decays at ≥ 41 1/s). An estimate
/// that over-reports it (a plant heavier than assumed) is benign, so the estimator assumes the
/// lighter mass. Measured (the 164 feasible Monte Carlo plants, case 2, realistic sensing, with
/// [`DSC_MIN_PERIODS`] = 2 and the pressure-stage observer still at 100 1/s, see
/// [`PRESSURE_OBSERVER_GAIN`]): plants saturated > 2 % of the time at 10 kHz 15 → 0 (worst
/// 7.7 → 1.5 %), worst max|e| 0.240 → 0.181 mm; at 1 kHz 35 → 1; w = 1.4 left 1 at 10 kHz and
/// 4 at 1 kHz, 1.8 and 2.2 0 and 1 with larger errors at 1 kHz (feasible p95 0.24 / 0.28 mm
/// against 0.22). The backstepping laws only: the flatness law
/// has no velocity-feedback damping of that mode to lose, and with 1.6 its nominal case-1 error
/// at 1 kHz rose from 0.016 to 0.10 mm (elbow), its feasible Monte Carlo worst at 10 kHz from
/// 3.3 to 5.0 mm, so with flatness + PIDOB the preset keeps 1.
pub const VELOCITY_MODEL_WEIGHT: f64 = 1.6;

/// Smallest DSC time constant in sampling periods (τ_eff = max(τ, n·h)): two periods, so that
/// τ = 1 ms holds at 10 kHz and is 2 ms at 1 kHz. With one period (τ = 1 ms at 1 kHz) and the
/// estimator weight above, 28 feasible Monte Carlo plants saturated on more than 2 % of the time
/// at 1 kHz (most on the elbow, up to 29 %); with two periods 1 (2.4 %).
pub const DSC_MIN_PERIODS: f64 = 2.0;

/// Smallest spool-loop time constant 1/k_i4 in sampling periods (see
/// [`BacksteppingGains::spool_gain_min_periods`]): k_14 = 900 1/s at 10 kHz, 500 1/s at 1 kHz.
/// Without the cap k_14 = 900 at 1 kHz (h·k_14 = 0.9) limit-cycles on a valve twice as fast as
/// modelled: the T_sv × 0.5 corner saturated 24.5 % of the time in case 2 and 41 % in case 1
/// (0.6 % and 0.01 % with the cap). A cap of 3 periods (333 1/s) measured worse over the 1 kHz
/// Monte Carlo (78 feasible plants saturating > 2 % of the time, against 56 with 2 periods).
pub const SPOOL_GAIN_MIN_PERIODS: f64 = 2.0;

/// Gain L_p of the pressure-stage observer (1/s), see [`super::backstepping`]. 200 rather than
/// 100: measured over the 164 feasible Monte Carlo plants (case 2, realistic sensing, 10 kHz),
/// with `velocity_source = measured` 3 plants limit-cycled at 100 (mc20, mc76, mc149: heavy
/// payloads, 3–8 % saturated) and none at 200; with the estimated velocity the feasible p95 /
/// worst max|e| go 0.115 / 0.181 → 0.090 / 0.136 mm (none chattering either way), at 1 kHz
/// 0.221 / 0.330 → 0.207 / 0.288 mm; the nominal plant moves by ≤ 0.001 mm. 300 measured
/// 0.081 / 0.120 mm at 10 kHz but more saturation (worst feasible 1.65 %, at 1 kHz 2.82 %).
pub const PRESSURE_OBSERVER_GAIN: f64 = 200.0;

/// Gain L_s of the spool-stage observer (1/s), see [`super::backstepping`].
pub const SPOOL_OBSERVER_GAIN: f64 = 300.0;

/// Duration of the start-up ramp-in of the demand (s): the metrics window starts at 1 s.
pub const STARTUP_RAMP_TIME: f64 = 1.0;

/// Backstepping gains k_i1…k_i4 of the `bench` preset (1/s, scaled coordinates m / MPa / V, see
/// [`super::backstepping`]): k_i = 80, 80, 150, 900 (shoulder) / 150 (elbow) 1/s, with the observer gains
/// Kd = [300 30; −30 300] 1/s, which satisfies Theorem 2 (Kd_ii = 300 > 1/(4·k_i2) = 0.003;
/// Kd12 = −Kd21; −Kd Hurwitz with eigenvalues −300 ± 30j and diagonally dominant); DSC time
/// constant 1 ms. The shoulder's spool gain k_14 = 900 (was 300): the spool loop is what a
/// valve slower than modelled weakens (its effective gain is k_14·T_sv,nominal/T_sv), and the
/// stiffer loop keeps the pressure–spool pair damped on such plants; capped at 500 1/s at 1 kHz
/// by [`SPOOL_GAIN_MIN_PERIODS`].
/// Measured over the 200 Monte Carlo plants (case 2, 10 kHz, realistic sensing) with the
/// velocity estimator at 400 rad/s: plants saturating on more than 2 % of the time while
/// feasible 66 → 20, worst max|e| over the feasible plants 0.33 → 0.18 mm (`eha-robustness`).
pub const BACKSTEPPING_GAINS: [[f64; 4]; 2] =
    [[80.0, 80.0, 150.0, 900.0], [80.0, 80.0, 150.0, 150.0]];

/// The flatness law's pressure-error gain k3 (1/s, eq. 53) in the `bench` preset (coupled_arm:
/// 300). Why (the limit cycle of flatness + PIDOB on the robustness envelope): the law inverts
/// the valve open-loop (eq. 54, u from the desired spool and its derivative with the nominal
/// T_sv), so on a valve faster than modelled the spool is (1 + T_sv·s)/(1 + T_sv,true·s) times
/// the desired one and the cancellation of the velocity and leakage terms of the pressure
/// equation in x*_i4 over-shoots at high frequency; with k3 = 300 the T_sv × 0.5 corner
/// saturated 48 % of the time (2.25 mm, case 2) and 46 of the 164 feasible Monte Carlo plants
/// chattered at 10 kHz (shoulder, T_sv,1 × 0.98 on average against × 1.37 over the others). A
/// stiffer pressure loop holds the pressure against that residual: measured (case 2, 10 kHz,
/// realistic sensing, estimator at 400 rad/s) k3 = 600 / 900 / 1200 / 1800: T_sv × 0.5 corner
/// 0.35 / 0.26 / 0.20 / 0.11 mm, feasible Monte Carlo p95 0.35 / 0.25 / 0.20 / 0.26 mm, but
/// chattering 38 / 40 / 47 / 73 plants, the velocity estimate's noise now being what reaches
/// the rail, hence [`FLATNESS_VELOCITY_BANDWIDTH`]. (The `coupled_arm` grid search, with the
/// estimator at 500 rad/s, lost stability in case 2 at k3 ≥ 600.)
pub const FLATNESS_PRESSURE_GAIN: f64 = 1200.0;

/// The velocity estimator's bandwidth (rad/s) with flatness + PIDOB in the `bench` preset (the
/// backstepping laws: [`VELOCITY_BANDWIDTH`]). The flatness law feeds the estimated velocity
/// through the pressure equation's γ1·v̂ term into the desired spool, with no velocity-error
/// damping of its own to filter it; a slower estimate passes less noise. Measured with k3 =
/// 1200 (case 2, 10 kHz, realistic sensing, 164 feasible Monte Carlo plants): 400 / 200 / 150 /
/// 120 rad/s: chattering 47 / 14 / 2 / 1 plants, p95 0.200 / 0.200 / 0.185 / 0.180 mm, worst
/// 0.343 / 0.250 / 0.228 / 0.247 mm (120 rad/s: worst infeasible plant 7.92 against 7.23 mm).
pub const FLATNESS_VELOCITY_BANDWIDTH: f64 = 150.0;

/// The weight of the nominal arm model in the disturbance observer of the `bench` preset
/// (`observer_coupling = observer_bias = 1`: the 2×2 reflected inertia and the arm's gravity,
/// Coriolis and centrifugal forces, see [`super::backstepping`]), on the equivalent mass of
/// `coupled_arm`; it leaves the observer only the model error. Measured against the diagonal
/// observer (case 2, realistic sensing; `eha-robustness`): nominal plant 0.016 / 0.039 → 0.013 /
/// 0.032 mm at 10 kHz, 0.021 / 0.074 → 0.017 / 0.061 mm at 1 kHz; over the 164 feasible Monte
/// Carlo plants at 10 kHz p95 0.127 → 0.118 mm, plants on the rail more than 2 % of the time
/// 21 → 15, but the worst 0.184 → 0.240 mm.
pub const OBSERVER_ARM_MODEL: f64 = 1.0;
