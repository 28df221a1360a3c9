//! The coupled disturbance observer (CDOB) of eq. (3)/(4), written for two actuators as eq. (46)/(47).
//!
//! Continuous-time form (SI units: velocities in m/s, accelerations in m/s²):
//!
//! ```text
//!   d̂    = Kd · (x̂₂ − x₂)                                   (46)
//!   x̂̇₂  = a_model − d̂,   a_model,i = (−K·x_i1 − b·x_i2 + A_p·x_i3)/m_i     (47)
//! ```
//!
//! with `x₂` the measured (or estimated) cylinder velocities, `x̂₂` the observer's velocity estimate and
//! `Kd` the 2×2 gain matrix (Kd11, Kd12; Kd21, Kd22). The decoupled high-gain observer (HDOB) is the
//! special case Kd12 = Kd21 = 0.
//!
//! **Sign.** The text dump prints `d̂ = −Kd·(x̂₂ − x₂)`. With eq. (2)'s `ẋ_i2 = … − d_i` that sign gives
//! `d̃̇ = +Kd·d̃ + ḋ`, an unstable observer, while the paper's own error equation (6)/(8) is
//! `d̃̇ = −Kd·d̃ + ḋ`. The sign adopted here is the one that yields eq. (8): then
//! `(x̂₂ − x₂)˙ = d − Kd·(x̂₂ − x₂)`, so the velocity error converges and `d̂ → d` with the dynamics of
//! `−Kd`, which is why Theorem 1 asks `−Kd` to be Hurwitz.
//!
//! **Discretisation.** The observer is propagated from one sample to the next once the new sample is
//! known, with the input `u = a_model + Kd·x₂` of the linear system `x̂̇₂ = −Kd·x̂₂ + u` interpolated
//! linearly between the two samples (first-order hold):
//! `x̂₂[k+1] = Φ·x̂₂[k] + Γ₀·u[k] + Γ₁·(u[k+1] − u[k])` with `Φ = e^{−Kd·h}`, `Γ₀ = ∫₀ʰ e^{−Kd·s} ds`
//! and `Γ₁ = ∫₀ʰ e^{−Kd·(h−s)}·(s/h) ds`, all from one 6×6 matrix exponential (valid for singular `Kd`
//! too). This is exact for piecewise-linear velocity and pressure between samples: a held (ZOH)
//! velocity would instead bias d̂ by about `Kd·h/2` times the acceleration (5 % at 1 kHz with
//! Kd = 100/s). The discrete observer has the eigenvalues `e^{λ·h}` of the continuous one, so it is
//! stable at 1 kHz as well as at 10 kHz for any Hurwitz `−Kd`, unlike forward Euler (unstable once
//! `|λ|·h > 2`).

use nalgebra::{Matrix2, SMatrix};

use crate::types::{StateVisitor, Vec2, VisitState};

/// Coupled disturbance observer, eq. (46)/(47). No heap allocation.
#[derive(Clone, Debug)]
pub struct CoupledDisturbanceObserver {
    gain: Matrix2<f64>,
    /// x̂_i2 (m/s), the observer's velocity estimate at the last sample.
    velocity_estimate: Vec2,
    /// The input u = a_model + Kd·x₂ (m/s²) at the last sample.
    last_input: Vec2,
    /// Whether a sample has been taken.
    started: bool,
    /// Discretisation cache: (h, Φ, Γ₀, Γ₁) for the last interval used.
    cache_h: f64,
    phi: Matrix2<f64>,
    gamma0: Matrix2<f64>,
    gamma1: Matrix2<f64>,
}

impl CoupledDisturbanceObserver {
    /// Observer with gain matrix `Kd` (1/s), rows = actuators: `d̂_i = Σ_j Kd_ij·(x̂_j2 − x_j2)`.
    pub fn new(gain: Matrix2<f64>) -> Self {
        Self {
            gain,
            velocity_estimate: Vec2::zeros(),
            last_input: Vec2::zeros(),
            started: false,
            cache_h: f64::NAN,
            phi: Matrix2::identity(),
            gamma0: Matrix2::zeros(),
            gamma1: Matrix2::zeros(),
        }
    }

    /// The decoupled high-gain observer (HDOB): `Kd = diag(kd11, kd22)`.
    pub fn decoupled(kd11: f64, kd22: f64) -> Self {
        Self::new(Matrix2::new(kd11, 0.0, 0.0, kd22))
    }

    /// The gain matrix Kd (1/s).
    pub fn gain(&self) -> &Matrix2<f64> {
        &self.gain
    }

    /// The observer's velocity estimate x̂_i2 (m/s) at the last sample.
    pub fn velocity_estimate(&self) -> Vec2 {
        self.velocity_estimate
    }

    /// Takes a sample: propagates x̂₂ over the `h` (s) elapsed since the previous sample, then
    /// returns d̂ = Kd·(x̂₂ − x₂) (m/s²), eq. (46). `velocity` is x₂ (m/s) and `model_acceleration` the
    /// bracket of eq. (47) divided by the model mass (m/s²), both sampled now. On the first sample the
    /// estimate starts at the measurement, so d̂ starts at zero.
    pub fn update(&mut self, h: f64, velocity: &Vec2, model_acceleration: &Vec2) -> Vec2 {
        let input = model_acceleration + self.gain * velocity;
        if !self.started {
            self.velocity_estimate = *velocity;
            self.started = true;
        } else if h > 0.0 && h.is_finite() {
            if h.to_bits() != self.cache_h.to_bits() {
                self.discretise(h);
            }
            self.velocity_estimate = self.phi * self.velocity_estimate
                + self.gamma0 * self.last_input
                + self.gamma1 * (input - self.last_input);
        }
        self.last_input = input;
        self.gain * (self.velocity_estimate - velocity)
    }

    fn discretise(&mut self, h: f64) {
        // In normalised time τ = t/h: x' = (−Kd·h)·x + h·u, u' = δ, δ' = 0, so
        // exp([[−Kd·h, I·h, 0], [0, 0, I], [0, 0, 0]]) = [[Φ, Γ₀, Γ₁], [0, I, I], [0, 0, I]].
        let mut a = SMatrix::<f64, 6, 6>::zeros();
        a.fixed_view_mut::<2, 2>(0, 0).copy_from(&(-self.gain * h));
        a.fixed_view_mut::<2, 2>(0, 2)
            .copy_from(&(Matrix2::identity() * h));
        a.fixed_view_mut::<2, 2>(2, 4)
            .copy_from(&Matrix2::identity());
        let e = a.exp();
        self.phi = e.fixed_view::<2, 2>(0, 0).into_owned();
        self.gamma0 = e.fixed_view::<2, 2>(0, 2).into_owned();
        self.gamma1 = e.fixed_view::<2, 2>(0, 4).into_owned();
        self.cache_h = h;
    }

    /// Forget the estimate: the next [`Self::update`] restarts from the measurement.
    pub fn reset(&mut self) {
        self.velocity_estimate = Vec2::zeros();
        self.last_input = Vec2::zeros();
        self.started = false;
    }
}

impl VisitState for CoupledDisturbanceObserver {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        self.velocity_estimate.visit_state(v);
        self.last_input.visit_state(v);
        self.started.visit_state(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Simulates ẋ₂ = a_model − d with a known d(t) and returns the final estimation error.
    fn run(kd: Matrix2<f64>, h: f64, t_end: f64, d: impl Fn(f64) -> Vec2) -> Vec2 {
        let mut obs = CoupledDisturbanceObserver::new(kd);
        let mut v = Vec2::zeros();
        let a_model = Vec2::new(0.3, -0.2);
        let n = (t_end / h).round() as usize;
        let mut err = Vec2::zeros();
        for k in 0..n {
            let t = k as f64 * h;
            err = d(t) - obs.update(h, &v, &a_model);
            // exact plant velocity update with the disturbance held over the step
            v += h * (a_model - d(t));
        }
        err
    }

    #[test]
    fn converges_to_a_constant_disturbance_at_10khz_and_1khz() {
        let kd = Matrix2::new(100.0, 10.0, -10.0, 100.0);
        for h in [1e-4, 1e-3] {
            let e = run(kd, h, 0.5, |_| Vec2::new(50.0, -20.0));
            assert!(e.norm() < 1e-6, "h = {h}: error {e}");
        }
    }

    #[test]
    fn stable_where_forward_euler_is_not() {
        // |λ|·h = 3: forward Euler would diverge; the exact discretisation converges.
        let kd = Matrix2::new(3000.0, 0.0, 0.0, 3000.0);
        let e = run(kd, 1e-3, 0.2, |_| Vec2::new(5.0, 5.0));
        assert!(e.norm() < 1e-6, "error {e}");
    }

    #[test]
    fn tracks_a_ramp_with_the_lag_of_minus_kd() {
        // d = r·t gives the steady error d̃ = Kd⁻¹·ḋ (eq. 8 at steady state).
        let kd = Matrix2::new(100.0, 10.0, -10.0, 100.0);
        let r = Vec2::new(100.0, 0.0);
        let e = run(kd, 1e-4, 1.0, |t| r * t);
        let expected = kd.try_inverse().unwrap() * r;
        assert!(
            (e - expected).norm() < 0.02 * expected.norm(),
            "{e} vs {expected}"
        );
    }
}
