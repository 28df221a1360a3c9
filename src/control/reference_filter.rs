//! Command filter: the demand's derivatives ẏ_ref, ÿ_ref from y_ref alone.
//!
//! A user who only has a position demand still needs ẏ_d and ÿ_d for the feed-forward terms of
//! the backstepping (eq. 14–17) and flatness (eq. 53) laws. [`CommandFilter`] estimates them with
//! a discrete *tracking observer of a chain of integrators* ([`ChainObserver`]): the sampled
//! demand is modelled as a polynomial of degree N − 1 (N = 4 states: y, ẏ, ÿ, y⃛), propagated
//! exactly over one sample by the Taylor (Pascal) matrix and corrected by the new sample, with
//! all N observer poles placed at z = e^{−ω_f·dt} (the image of a critically damped continuous
//! bandwidth ω_f). The design is redone whenever dt changes.
//!
//! Accuracy and lag. Demands that are polynomials of degree ≤ N − 1 are reproduced exactly
//! once the transient has died out (about 2N/ω_f). For a sinusoid of frequency ω ≪ ω_f the
//! estimate of the k-th derivative has a relative error of about C(N, k)·(ω/ω_f)^{N−k}: with
//! the default ω_f = 200 rad/s and the paper's fastest demand (1 Hz) that is ~0.01 % on the
//! position and velocity and ~0.6 % on the acceleration, i.e. the equivalent phase lag of ÿ is
//! ~0.35° (0.0059 rad) and of ẏ ~0.01°. The price of a higher ω_f is a larger transient on a
//! demand step (ÿ peaks ~ω_f²·Δy).
//!
//! The filter starts from the first sample at rest (y = y_0, derivatives zero): no kick.
//! Its output position is the filtered one, so position, velocity and acceleration are
//! consistent; for the paper's demands it differs from y_ref by < 1e-7 m after the transient.

use nalgebra::{SMatrix, SVector};

use super::{ControllerKind, Preset};
use crate::tunables::tunables;
use crate::types::{Demand, StateVisitor, Vec2, VisitState};

/// A discrete tracking observer of an N-fold integrator chain (see the module docs).
///
/// The state is kept in scaled form ξ_k = dt^k·y^(k), in which the transition matrix is the
/// constant Pascal matrix Φ_jk = 1/(k − j)! and the design is well conditioned at any dt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainObserver<const N: usize> {
    bandwidth: f64,
    /// Smallest pole time constant in sampling periods: the design uses
    /// ω_eff = min(ω_f, 1/(n·dt)) (0: ω_f at every rate). See [`Self::with_min_periods`].
    min_periods: f64,
    gain: SVector<f64, N>,
    /// Sampling period the gain was designed for (s); 0 until the first sample with a usable
    /// period (a finite placeholder, so that every state serializes and restores).
    dt_design: f64,
    xi: SVector<f64, N>,
    started: bool,
}

fn pascal<const N: usize>() -> SMatrix<f64, N, N> {
    let mut phi = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let mut f = 1.0;
        for k in j..N {
            if k > j {
                f /= (k - j) as f64;
            }
            phi[(j, k)] = f;
        }
    }
    phi
}

impl<const N: usize> ChainObserver<N> {
    /// A new observer with all poles at the image of `bandwidth` (rad/s, > 0).
    pub fn new(bandwidth: f64) -> Result<Self, String> {
        if !(bandwidth.is_finite() && bandwidth > 0.0) {
            return Err(format!(
                "observer bandwidth must be > 0 rad/s, got {bandwidth}"
            ));
        }
        Ok(Self {
            bandwidth,
            min_periods: 0.0,
            gain: SVector::zeros(),
            dt_design: 0.0,
            xi: SVector::zeros(),
            started: false,
        })
    }

    /// As [`Self::new`], with the bandwidth capped at 1/(`min_periods`·dt) for a sampling
    /// period dt (`min_periods` ≥ 0; 0: no cap): the poles then never move closer to the origin
    /// of the z-plane than e^{−1/min_periods}, so one setting serves a fast rate (ω_f governs)
    /// and a slow one, where the same ω_f would pass √(ω_f³·dt) times more sensor noise.
    pub fn with_min_periods(bandwidth: f64, min_periods: f64) -> Result<Self, String> {
        if !(min_periods.is_finite() && min_periods >= 0.0) {
            return Err(format!(
                "observer min_periods must be a number >= 0, got {min_periods}"
            ));
        }
        Ok(Self {
            min_periods,
            ..Self::new(bandwidth)?
        })
    }

    /// The bandwidth ω_f (rad/s).
    pub fn bandwidth(&self) -> f64 {
        self.bandwidth
    }

    /// The bandwidth (rad/s) the observer uses at sampling period `dt` (s): ω_f, capped at
    /// 1/(min_periods·dt) when min_periods > 0.
    pub fn effective_bandwidth(&self, dt: f64) -> f64 {
        if self.min_periods > 0.0 {
            self.bandwidth.min(1.0 / (self.min_periods * dt))
        } else {
            self.bandwidth
        }
    }

    /// Observer gain (Ackermann) placing all eigenvalues of (I − K·C)·Φ at z = e^{−ω_f·dt}.
    fn design(&mut self, dt: f64) -> bool {
        let phi = pascal::<N>();
        let r = (-self.effective_bandwidth(dt) * dt).exp();
        // Observability matrix of (Φ, C·Φ), C = e_0ᵀ.
        let mut obs = SMatrix::<f64, N, N>::zeros();
        let mut row = phi.row(0).into_owned();
        for i in 0..N {
            obs.set_row(i, &row);
            row *= phi;
        }
        let Some(inv) = obs.try_inverse() else {
            return false;
        };
        let shifted = phi - SMatrix::<f64, N, N>::identity() * r;
        let mut alpha = SMatrix::<f64, N, N>::identity();
        for _ in 0..N {
            alpha *= shifted;
        }
        let mut e_last = SVector::<f64, N>::zeros();
        e_last[N - 1] = 1.0;
        self.gain = alpha * (inv * e_last);
        self.dt_design = dt;
        true
    }

    /// One sample of the measured signal `y`; returns [y, ẏ, ÿ, …] (SI, unscaled). A
    /// non-positive or non-finite `dt` returns the current estimate unchanged.
    pub fn step(&mut self, dt: f64, y: f64) -> SVector<f64, N> {
        self.step_with_acceleration(dt, y, 0.0)
    }

    /// As [`Self::step`], with a *known* part `a_known` (m/s² for a position signal) of the
    /// second derivative, held over the coming sample: the chain then only has to estimate the
    /// unknown remainder, whose estimate is state 2 (returned as is; the total second
    /// derivative is `a_known + x[2]`). The error dynamics, and so the pole placement, are the
    /// same as without the input. Needs N ≥ 3; for N < 3 the input is ignored.
    pub fn step_with_acceleration(&mut self, dt: f64, y: f64, a_known: f64) -> SVector<f64, N> {
        if !self.started {
            self.started = true;
            self.xi = SVector::zeros();
            self.xi[0] = y;
            if dt.is_finite() && dt > 0.0 {
                self.design(dt);
            }
            return self.unscaled();
        }
        if !(dt.is_finite() && dt > 0.0) {
            return self.unscaled();
        }
        if dt != self.dt_design {
            let old = self.dt_design;
            if !self.design(dt) {
                return self.unscaled();
            }
            if old > 0.0 {
                let ratio = dt / old;
                let mut f = 1.0;
                for k in 0..N {
                    self.xi[k] *= f;
                    f *= ratio;
                }
            }
        }
        let mut pred = pascal::<N>() * self.xi;
        if N >= 3 && a_known.is_finite() {
            // The input acts like the acceleration state over the sample (scaled: ξ2 = dt²·a).
            let a = a_known * dt * dt;
            pred[0] += 0.5 * a;
            pred[1] += a;
        }
        self.xi = pred + self.gain * (y - pred[0]);
        self.unscaled()
    }

    fn unscaled(&self) -> SVector<f64, N> {
        let mut out = self.xi;
        if self.dt_design > 0.0 {
            let mut f = 1.0;
            for k in 1..N {
                f /= self.dt_design;
                out[k] *= f;
            }
        }
        out
    }

    /// Back to the initial state (the next sample restarts at rest).
    pub fn reset(&mut self) {
        self.xi = SVector::zeros();
        self.started = false;
    }
}

impl<const N: usize> VisitState for ChainObserver<N> {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for k in 0..N {
            v.real(&mut self.xi[k]);
        }
        // The scaled state is only meaningful with the period it was scaled by.
        let designed = self.dt_design;
        v.real(&mut self.dt_design);
        self.started.visit_state(v);
        // The gain is a function of (bandwidth, dt_design): redesign only when a restoring
        // visitor changed the period, so that a visitor that only reads costs no design.
        if self.dt_design.to_bits() != designed.to_bits()
            && self.dt_design.is_finite()
            && self.dt_design > 0.0
        {
            let dt = self.dt_design;
            self.design(dt);
        }
    }
}

tunables! {
    /// Parameters of the [`CommandFilter`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct CommandFilterParams, presets(preset: Preset, kind: ControllerKind) {
        /// Bandwidth of the command filter deriving y_ref_der, y_ref_der2 from y_ref
        /// (reference_source = filtered)
        ///
        /// ω_f of the fourth-order tracking observer: all poles at e^{−ω_f·dt} (see the module
        /// docs for the resulting lag).
        #[fmu("command_filter_bandwidth", "rad/s", 1e-3, 1e7)]
        #[preset(_ => 200.0)]
        pub bandwidth: f64,
    }
}

impl Default for CommandFilterParams {
    fn default() -> Self {
        Self::preset(Preset::Paper, ControllerKind::CdobBackstepping)
    }
}

/// Derives ẏ_ref and ÿ_ref from y_ref, one fourth-order [`ChainObserver`] per actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandFilter {
    params: CommandFilterParams,
    ch: [ChainObserver<4>; 2],
}

impl CommandFilter {
    /// Err if the bandwidth is not a positive number.
    pub fn new(params: CommandFilterParams) -> Result<Self, String> {
        let c = ChainObserver::<4>::new(params.bandwidth)?;
        Ok(Self { params, ch: [c, c] })
    }

    /// The parameters in use.
    pub fn params(&self) -> &CommandFilterParams {
        &self.params
    }

    /// One sample of the position demand `y_ref` (m); returns the filtered demand with its
    /// velocity (m/s) and acceleration (m/s²).
    pub fn step(&mut self, dt: f64, y_ref: Vec2) -> Demand {
        let mut d = Demand::default();
        for i in 0..2 {
            let x = self.ch[i].step(dt, y_ref[i]);
            d.position[i] = x[0];
            d.velocity[i] = x[1];
            d.acceleration[i] = x[2];
        }
        d
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        for c in self.ch.iter_mut() {
            c.reset();
        }
    }
}

impl VisitState for CommandFilter {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for c in self.ch.iter_mut() {
            c.visit_state(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::DemandCase;

    #[test]
    fn observer_poles_are_where_designed() {
        for &dt in &[1e-4, 1e-3] {
            let mut o = ChainObserver::<4>::new(200.0).unwrap();
            assert!(o.design(dt));
            let m = (SMatrix::<f64, 4, 4>::identity()
                - o.gain * SMatrix::<f64, 1, 4>::new(1.0, 0.0, 0.0, 0.0))
                * pascal::<4>();
            // Characteristic polynomial check: (M − rI)^4 = 0 for a 4-fold eigenvalue r.
            let r = (-200.0 * dt).exp();
            let mut p = SMatrix::<f64, 4, 4>::identity();
            for _ in 0..4 {
                p *= m - SMatrix::<f64, 4, 4>::identity() * r;
            }
            assert!(p.norm() < 1e-9, "dt={dt}: {}", p.norm());
        }
    }

    /// On the paper's sinusoids, after a 1 s transient: ẏ within 0.05 % and ÿ within 1 % of the
    /// analytic amplitudes, at 10 kHz and 1 kHz.
    #[test]
    fn derivatives_match_analytic_on_paper_demands() {
        for case in [DemandCase::Case1, DemandCase::Case2] {
            for &dt in &[1e-4_f64, 1e-3] {
                let mut f = CommandFilter::new(CommandFilterParams::default()).unwrap();
                let w = case.omega();
                let a = 0.029;
                let mut worst = [[0.0f64; 3]; 2];
                let n = (4.0_f64 / dt).round() as usize;
                for k in 0..=n {
                    let t = k as f64 * dt;
                    let exact = case.demand(t, crate::params::table1::STROKE);
                    let est = f.step(dt, exact.position);
                    if t >= 1.0 {
                        for i in 0..2 {
                            worst[i][0] =
                                worst[i][0].max((est.position[i] - exact.position[i]).abs() / a);
                            worst[i][1] = worst[i][1]
                                .max((est.velocity[i] - exact.velocity[i]).abs() / (a * w[i]));
                            worst[i][2] = worst[i][2].max(
                                (est.acceleration[i] - exact.acceleration[i]).abs()
                                    / (a * w[i] * w[i]),
                            );
                        }
                    }
                }
                println!("{case:?} dt={dt}: relative errors {worst:?}");
                for (i, e) in worst.iter().enumerate() {
                    // C(4,k)·(ω/ω_f)^{4−k} predicts these levels; allow 1.5x.
                    let r = w[i] / 200.0;
                    assert!(
                        e[0] < 1.5 * r.powi(4) + 1e-9,
                        "{case:?} dt={dt} act {i}: y {e:?}"
                    );
                    assert!(
                        e[1] < 1.5 * 4.0 * r.powi(3) + 1e-9,
                        "{case:?} dt={dt} act {i}: v {e:?}"
                    );
                    assert!(
                        e[2] < 1.5 * 6.0 * r.powi(2),
                        "{case:?} dt={dt} act {i}: a {e:?}"
                    );
                    assert!(e[1] < 5e-4 && e[2] < 1e-2);
                }
            }
        }
    }

    /// Starting on a non-zero constant demand produces no transient at all.
    #[test]
    fn starts_without_a_kick() {
        let mut f = CommandFilter::new(CommandFilterParams::default()).unwrap();
        let y = Vec2::new(0.012, -0.02);
        for _ in 0..1000 {
            let d = f.step(1e-4, y);
            assert!((d.position - y).norm() < 1e-15);
            assert!(d.velocity.norm() < 1e-12 && d.acceleration.norm() < 1e-9);
        }
    }

    /// Exact for a cubic once converged, and across a change of dt.
    #[test]
    fn exact_for_cubics_across_dt_change() {
        let y = |t: f64| 0.01 + 0.02 * t - 0.03 * t * t + 0.004 * t * t * t;
        let yd = |t: f64| 0.02 - 0.06 * t + 0.012 * t * t;
        let ydd = |t: f64| -0.06 + 0.024 * t;
        let mut f = ChainObserver::<4>::new(200.0).unwrap();
        let mut t = 0.0;
        for k in 0..3000 {
            let dt = if k < 1500 { 1e-4 } else { 1e-3 };
            t += dt;
            let x = f.step(dt, y(t));
            if k > 1200 {
                assert!((x[0] - y(t)).abs() < 1e-10, "{k}: {} vs {}", x[0], y(t));
                assert!((x[1] - yd(t)).abs() < 1e-6, "{k}: {} vs {}", x[1], yd(t));
                assert!((x[2] - ydd(t)).abs() < 1e-3, "{k}: {} vs {}", x[2], ydd(t));
            }
        }
    }

    #[test]
    fn min_periods_caps_the_bandwidth_at_slow_rates_only() {
        let c = ChainObserver::<3>::with_min_periods(300.0, 5.0).unwrap();
        assert_eq!(c.effective_bandwidth(1e-4), 300.0);
        assert_eq!(c.effective_bandwidth(1e-3), 200.0);
        assert_eq!(
            ChainObserver::<3>::new(300.0)
                .unwrap()
                .effective_bandwidth(1e-3),
            300.0
        );
        assert!(ChainObserver::<3>::with_min_periods(300.0, -1.0).is_err());
        // The capped observer at 1 kHz is the plain one at 200 rad/s, sample for sample.
        let (mut capped, mut plain) = (c, ChainObserver::<3>::new(200.0).unwrap());
        for k in 0..200 {
            let y = (k as f64 * 1e-3 * 7.0).sin();
            assert_eq!(capped.step(1e-3, y), plain.step(1e-3, y));
        }
    }

    #[test]
    fn rejects_bad_bandwidth_and_resets() {
        assert!(CommandFilter::new(CommandFilterParams { bandwidth: 0.0 }).is_err());
        assert!(CommandFilter::new(CommandFilterParams {
            bandwidth: f64::NAN
        })
        .is_err());
        let mut f = CommandFilter::new(CommandFilterParams::default()).unwrap();
        f.step(1e-4, Vec2::new(0.01, 0.0));
        f.step(1e-4, Vec2::new(0.02, 0.0));
        f.reset();
        let d = f.step(1e-4, Vec2::new(0.005, 0.0));
        assert_eq!(d.position[0], 0.005);
        assert_eq!(d.velocity[0], 0.0);
    }
}
