//! Velocity estimate from the measured cylinder positions and, model-aided, load pressures.
//!
//! The bench measures cylinder positions and pressures, not velocities, and a design that assumes
//! a perfect velocity degrades badly when the velocity is differentiated from a noisy position:
//! a controller for the bench needs an estimate of its own and must be judged with sensor noise. [`VelocityEstimator`]
//! runs one third-order tracking observer per actuator ([`ChainObserver`]`<3>`: position,
//! velocity and acceleration, the acceleration modelled as locally constant), with all three
//! poles at z = e^{−ω_v·dt}. It needs no model of the actuator or the load, so it stays right
//! on the coupled arm whose reflected mass varies several-fold with posture.
//!
//! Lag and noise. For a sinusoid of frequency ω ≪ ω_v the velocity error is about
//! 3·(ω/ω_v)² of the velocity amplitude (in phase with the acceleration, so it acts like a
//! small mass error rather than a delay), and a ramp or a parabola is followed without error.
//! White position noise of RMS σ sampled at dt gives a velocity noise of RMS
//! ≈ 1.3·σ·sqrt(dt·ω_v³) (measured for ω_v = 300…1000 rad/s at 10 kHz). On the paper's case-2
//! demand (1 Hz, 0.18 m/s amplitude) with 1 µm RMS noise at 10 kHz (measured by the tests
//! below; `bandwidth_trade_off_is_monotone` prints the whole trade-off):
//!
//! | ω_v (rad/s) | noise part (mm/s RMS) | lag error (mm/s max) |
//! |---|---|---|
//! | 300 | 0.068 | 0.24 |
//! | 500 (default) | 0.15 | 0.084 |
//! | 1000 | 0.41 | 0.021 |
//!
//! The default 500 rad/s was chosen in closed loop: with the flatness controller on the coupled
//! arm, 300 rad/s saturated the valve 2.7–4.9 % of the time (lag inside the velocity loop),
//! 500 rad/s under 1 %. At 1 kHz the same noise gives 0.42 mm/s RMS.
//!
//! [`VelocityModel::Hydraulic`] adds the model acceleration (A_p·p_L − b·v̂ − K·y)/m from the
//! measured load pressure as a known input (the same observer, same poles, which then only
//! estimates the remainder F_L/m + model error). On the coupled arm with the equivalent mass the
//! remainder varies far less than the acceleration itself, so a lower bandwidth gives both less
//! noise and less lag ([`VelocityEstimatorParams::coupled_arm`]). On the paper's lumped 3.35 kg
//! the remainder is the whole load (hundreds of m/s²), which is why
//! [`VelocityEstimatorParams::default`] is kinematic; the controller chooses per configuration
//! (`velocity_estimator_model_weight`, default 1: model-aided with the design mass).
//!
//! Mass error. The model part integrates A_p·p_L/m, so for a motion well above ω_v the estimate
//! is the velocity times m_true/m: an estimator that assumes more mass than the plant has
//! *under-reports* a fast oscillation (the hydraulic mode, ~60 Hz on the shoulder), and a
//! backstepping loop that damps that mode through its velocity feedback loses the damping. On
//! the robustness envelope that is what limit-cycled the `bench` preset (see
//! [`crate::control::bench`]): the preset's estimator therefore assumes a lighter mass (m/w with
//! `velocity_estimator_model_weight` w = 1.6, [`crate::control::bench::VELOCITY_MODEL_WEIGHT`]),
//! for which a heavier plant over-reports instead, which is benign. `mass_error_sets_the_fast_gain`
//! measures the effect.

use super::bench;
use super::nominal::NominalActuator;
use super::reference_filter::ChainObserver;
use super::{ControllerKind, Preset};
use crate::tunables::tunables;
use crate::types::{Measurement, StateVisitor, Vec2, VisitState};

/// What the velocity observer assumes about the acceleration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(i32)]
pub enum VelocityModel {
    /// Kinematic: the acceleration is an unknown, locally constant state (no model at all).
    Kinematic = 1,
    /// Hydraulic: the acceleration is (A_p·p_L − b·v̂ − K·y)/m from the measured load pressure
    /// and the nominal actuator (m its current model mass), plus an unknown, locally constant
    /// remainder (the load F_L/m and all model error). Needs a good mass: on the coupled arm
    /// the equivalent mass; on the paper's lumped 3.35 kg the remainder is the whole load.
    Hydraulic = 2,
}

tunables! {
    /// Parameters of the [`VelocityEstimator`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct VelocityEstimatorParams, presets(preset: Preset, kind: ControllerKind) {
        /// Bandwidth of the velocity estimator from the measured positions and load pressures
        /// (velocity_source = estimated; bench: {bench} with the backstepping laws,
        /// {bench:flatness_pidob} with flatness)
        ///
        /// ω_v of the third-order tracking observer: all poles at e^{−ω_v·dt}. The presets:
        /// `paper` 500 rad/s, `coupled_arm` [`COUPLED_ARM_BANDWIDTH`], `bench`
        /// [`bench::VELOCITY_BANDWIDTH`] and [`bench::FLATNESS_VELOCITY_BANDWIDTH`].
        #[fmu("velocity_estimator_bandwidth", "rad/s", 1e-3, 1e7)]
        #[preset(
            Paper => 500.0,
            CoupledArm => COUPLED_ARM_BANDWIDTH,
            Bench if kind == FlatnessPidob => bench::FLATNESS_VELOCITY_BANDWIDTH,
            Bench => bench::VELOCITY_BANDWIDTH,
        )]
        pub bandwidth: f64,
        /// Acceleration model used by [`VelocityEstimator::step_measured`]. Kinematic in every
        /// preset (the controllers weigh the hydraulic model in with
        /// `velocity_estimator_model_weight`).
        #[preset(_ => VelocityModel::Kinematic)]
        pub model: VelocityModel,
        /// Smallest pole time constant of the velocity estimator in sampling periods n: it runs
        /// at min(velocity_estimator_bandwidth, 1/(n*h)) (0: the bandwidth at every rate; bench:
        /// {bench}, i.e. 200 rad/s at 1 kHz)
        ///
        /// The `bench` preset's cap ([`bench::VELOCITY_MIN_PERIODS`]) keeps 1 kHz from passing
        /// √10 times the 10 kHz noise.
        #[fmu("velocity_estimator_min_periods", "1", 0.0, 1e6)]
        #[preset(Bench => bench::VELOCITY_MIN_PERIODS, _ => 0.0)]
        pub min_periods: f64,
    }
}

/// Bandwidth of the (model-aided) velocity estimator in the `coupled_arm` preset (rad/s). With
/// 1 µm / 0.05 bar sensor noise at 10 kHz, 1000 rad/s gave 0.008 / 0.033 mm (case 1) against
/// 0.15 mm and saturation with 300 rad/s, whose lag eats the position loop's phase margin.
pub const COUPLED_ARM_BANDWIDTH: f64 = 1000.0;

impl Default for VelocityEstimatorParams {
    /// The `paper` preset's: kinematic at 500 rad/s.
    fn default() -> Self {
        Self::preset(Preset::Paper, ControllerKind::CdobBackstepping)
    }
}

impl VelocityEstimatorParams {
    /// For the coupled arm with the equivalent mass in the nominal actuators: the hydraulic
    /// model at 300 rad/s. Measured with the flatness controller's coupled-arm preset on the
    /// coupled plant, case 2, 1 µm / 0.05 bar RMS sensor noise (max|e| shoulder / elbow, share
    /// of time saturated): model mass exact 0.007 / 0.026 mm at 10 kHz, 0.007 / 0.033 mm at
    /// 1 kHz, no saturation; with the model mass 1.5× too large 0.007 / 0.021 mm (10 kHz) and
    /// 0.036 / 0.054 mm with 1.8 % saturation (1 kHz); 0.7× 0.010 / 0.035 mm. The kinematic
    /// default at 500 rad/s saturates 5–9 % of the time with the 1.5× mass.
    pub fn coupled_arm() -> Self {
        Self {
            bandwidth: 300.0,
            model: VelocityModel::Hydraulic,
            min_periods: 0.0,
        }
    }
}

/// Velocity (and acceleration) of both cylinders from their measured positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityEstimator {
    params: VelocityEstimatorParams,
    ch: [ChainObserver<3>; 2],
    accel: Vec2,
    vel: Vec2,
}

impl VelocityEstimator {
    /// Err if the bandwidth is not a positive number.
    pub fn new(params: VelocityEstimatorParams) -> Result<Self, String> {
        let c = ChainObserver::<3>::with_min_periods(params.bandwidth, params.min_periods)?;
        Ok(Self {
            params,
            ch: [c, c],
            accel: Vec2::zeros(),
            vel: Vec2::zeros(),
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &VelocityEstimatorParams {
        &self.params
    }

    /// One sample of the measured positions (m) with the kinematic model (whatever
    /// [`VelocityEstimatorParams::model`] says); returns the velocity estimate (m/s). The first
    /// sample after construction or reset starts the observer at rest at that position.
    pub fn step(&mut self, dt: f64, position: Vec2) -> Vec2 {
        for i in 0..2 {
            let x = self.ch[i].step(dt, position[i]);
            self.vel[i] = x[1];
            self.accel[i] = x[2];
        }
        self.vel
    }

    /// One sample with the configured [`VelocityModel`]: positions (and, for the hydraulic
    /// model, load pressures) from `meas`; `nominal` supplies A_p, b, K and the current model
    /// mass m of each actuator. Returns the velocity estimate (m/s).
    pub fn step_measured(
        &mut self,
        dt: f64,
        meas: &Measurement,
        nominal: &[NominalActuator; 2],
    ) -> Vec2 {
        if self.params.model == VelocityModel::Kinematic {
            return self.step(dt, meas.position);
        }
        for (i, n) in nominal.iter().enumerate() {
            let h = &n.hydraulics;
            let a_model = if n.mass > 0.0 {
                h.model_acceleration(meas.position[i], self.vel[i], meas.load_pressure[i], n.mass)
            } else {
                0.0
            };
            let x = self.ch[i].step_with_acceleration(dt, meas.position[i], a_model);
            self.vel[i] = x[1];
            self.accel[i] = a_model + x[2];
        }
        self.vel
    }

    /// The acceleration estimate (m/s²) of the last sample.
    pub fn acceleration(&self) -> Vec2 {
        self.accel
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        for c in self.ch.iter_mut() {
            c.reset();
        }
        self.accel = Vec2::zeros();
        self.vel = Vec2::zeros();
    }
}

impl VisitState for VelocityEstimator {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for c in self.ch.iter_mut() {
            c.visit_state(v);
        }
        self.accel.visit_state(v);
        self.vel.visit_state(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::NormalRng;
    use crate::types::DemandCase;

    /// RMS velocity error and max noise-free error on the paper's case-2 demand (1 Hz on
    /// actuator 2) with `sigma` RMS white position noise.
    fn run(bandwidth: f64, dt: f64, sigma: f64) -> (Vec2, Vec2) {
        let mut est = VelocityEstimator::new(VelocityEstimatorParams {
            bandwidth,
            ..Default::default()
        })
        .unwrap();
        let mut clean = est;
        let mut g = NormalRng::new(0x9E37_79B9_7F4A_7C15);
        let (mut sq, mut worst_clean, mut n) = (Vec2::zeros(), Vec2::zeros(), 0.0);
        let steps = (5.0 / dt).round() as usize;
        for k in 0..=steps {
            let t = k as f64 * dt;
            let d = DemandCase::Case2.demand(t, crate::params::table1::STROKE);
            let noisy = d.position + Vec2::new(sigma * g.normal(), sigma * g.normal());
            let v = est.step(dt, noisy);
            let vc = clean.step(dt, d.position);
            if t >= 1.0 {
                for i in 0..2 {
                    sq[i] += (v[i] - d.velocity[i]).powi(2);
                    worst_clean[i] = worst_clean[i].max((vc[i] - d.velocity[i]).abs());
                }
                n += 1.0;
            }
        }
        (sq.map(|s| (s / n).sqrt()), worst_clean)
    }

    /// 1 µm RMS position noise at 10 kHz, case-2 demand (amplitudes 0.146 and 0.182 m/s): the
    /// velocity error RMS stays under 0.25 mm/s (measured 0.16) and the noise-free lag error
    /// under 0.15 mm/s (measured 0.084).
    #[test]
    fn noisy_sinusoid_at_10khz() {
        let (rms, lag) = run(VelocityEstimatorParams::default().bandwidth, 1e-4, 1e-6);
        println!("10 kHz, 1 um noise: RMS error {rms:?} m/s, noise-free max error {lag:?} m/s");
        assert!(rms.max() < 2.5e-4, "{rms:?}");
        assert!(lag.max() < 1.5e-4, "{lag:?}");
        // Without noise the RMS error is the lag alone; the noise part is what the noise added,
        // predicted ≈ 1.3·σ·sqrt(dt·ω_v³).
        let w = VelocityEstimatorParams::default().bandwidth;
        let (rms0, _) = run(w, 1e-4, 0.0);
        let noise = (rms.max().powi(2) - rms0.max().powi(2)).sqrt();
        let predicted = 1.3e-6 * (1e-4 * w.powi(3)).sqrt();
        assert!(
            noise > 0.7 * predicted && noise < 1.4 * predicted,
            "noise part {noise} m/s vs {predicted}"
        );
    }

    /// The same at 1 kHz (measured: 0.43 mm/s RMS, lag 0.07 mm/s): the noise enters ten times
    /// less often but each sample weighs more.
    #[test]
    fn noisy_sinusoid_at_1khz() {
        let (rms, lag) = run(VelocityEstimatorParams::default().bandwidth, 1e-3, 1e-6);
        println!("1 kHz, 1 um noise: RMS error {rms:?} m/s, noise-free max error {lag:?} m/s");
        assert!(rms.max() < 6e-4, "{rms:?}");
        assert!(lag.max() < 1.5e-4, "{lag:?}");
    }

    /// Trade-off table, printed for the documentation (`cargo test -- --nocapture`).
    #[test]
    fn bandwidth_trade_off_is_monotone() {
        let mut prev_noise = 0.0;
        let mut prev_lag = f64::INFINITY;
        for &w in &[100.0, 200.0, 300.0, 500.0, 1000.0] {
            let (rms, lag) = run(w, 1e-4, 1e-6);
            let (rms0, _) = run(w, 1e-4, 0.0);
            let noise = (rms.max().powi(2) - rms0.max().powi(2)).max(0.0).sqrt();
            println!(
                "w_v={w}: RMS err {:.3e}, noise part {:.3e}, lag max {:.3e} m/s",
                rms.max(),
                noise,
                lag.max()
            );
            assert!(noise > prev_noise && lag.max() < prev_lag);
            prev_noise = noise;
            prev_lag = lag.max();
        }
    }

    /// The hydraulic model on an actuator with a large mass (200 kg) and a constant load, 1 Hz
    /// motion, 100 rad/s bandwidth (measured max errors at 10 kHz / 1 kHz: kinematic 2.1 / 2.0
    /// mm/s; hydraulic with the right mass 0.0024 / 0.023 mm/s, the residue of holding the
    /// model acceleration over a sample; with a 20 % mass error 0.35 / 0.32 mm/s).
    #[test]
    fn hydraulic_model_reduces_the_lag() {
        use crate::params::HydraulicParams;
        let h = HydraulicParams::default();
        let (m_true, f_load) = (200.0, 300.0);
        for &dt in &[1e-4, 1e-3] {
            let worst = |model: VelocityModel, m_model: f64| -> f64 {
                let params = VelocityEstimatorParams {
                    bandwidth: 100.0,
                    model,
                    min_periods: 0.0,
                };
                let mut est = VelocityEstimator::new(params).unwrap();
                let mut nominal = [NominalActuator::paper(0), NominalActuator::paper(1)];
                for n in nominal.iter_mut() {
                    n.mass = m_model;
                }
                let w = 2.0 * std::f64::consts::PI;
                let mut worst: f64 = 0.0;
                for k in 0..(3.0_f64 / dt).round() as usize {
                    let t = k as f64 * dt;
                    let (y, v, a) = (
                        0.029 * (w * t).sin(),
                        0.029 * w * (w * t).cos(),
                        -0.029 * w * w * (w * t).sin(),
                    );
                    let p = (m_true * a + h.viscous_damping * v + f_load) / h.piston_area;
                    let meas = Measurement {
                        position: Vec2::new(y, -y),
                        load_pressure: Vec2::new(
                            p,
                            (m_true * -a + h.viscous_damping * -v + f_load) / h.piston_area,
                        ),
                        ..Default::default()
                    };
                    let ve = est.step_measured(dt, &meas, &nominal);
                    if t >= 1.0 {
                        worst = worst.max((ve[0] - v).abs()).max((ve[1] + v).abs());
                    }
                }
                worst
            };
            let kin = worst(VelocityModel::Kinematic, m_true);
            let exact = worst(VelocityModel::Hydraulic, m_true);
            let off = worst(VelocityModel::Hydraulic, 1.2 * m_true);
            println!("dt={dt}: kinematic {kin:.3e}, hydraulic exact mass {exact:.3e}, 20 % off {off:.3e} m/s");
            assert!(exact < 0.02 * kin, "{exact} vs {kin}");
            assert!(off < 0.3 * kin, "{off} vs {kin}");
        }
    }

    /// In-phase gain Σ v̂·v / Σ v² of the hydraulic-model estimator (400 rad/s, 10 kHz) on a
    /// 60 Hz, 0.5 mm oscillation of an actuator of true mass `m_true` (no load) when it assumes
    /// the mass `m_assumed`.
    fn fast_gain(m_true: f64, m_assumed: f64) -> f64 {
        use crate::params::HydraulicParams;
        let h = HydraulicParams::default();
        let params = VelocityEstimatorParams {
            bandwidth: 400.0,
            model: VelocityModel::Hydraulic,
            min_periods: 0.0,
        };
        let mut est = VelocityEstimator::new(params).unwrap();
        let mut nominal = [NominalActuator::paper(0), NominalActuator::paper(1)];
        for n in nominal.iter_mut() {
            n.mass = m_assumed;
        }
        let (w, amp, dt) = (2.0 * std::f64::consts::PI * 60.0, 5e-4, 1e-4);
        let (mut cross, mut square) = (0.0, 0.0);
        for k in 0..(0.5 / dt) as usize {
            let t = k as f64 * dt;
            let (y, v, a) = (
                amp * (w * t).sin(),
                amp * w * (w * t).cos(),
                -amp * w * w * (w * t).sin(),
            );
            let p = (m_true * a + h.viscous_damping * v) / h.piston_area;
            let meas = Measurement {
                position: Vec2::new(y, y),
                load_pressure: Vec2::new(p, p),
                ..Default::default()
            };
            let ve = est.step_measured(dt, &meas, &nominal);
            if t >= 0.2 {
                cross += ve[0] * v;
                square += v * v;
            }
        }
        cross / square
    }

    /// The mechanism of the `bench` preset's lighter estimator mass: on a plant 0.6 times as
    /// heavy as the design mass (m = 300 kg, the shoulder's order) the estimator that assumes
    /// the design mass reports a 60 Hz oscillation at a fraction of its velocity (measured
    /// in-phase gain 0.836), the one that assumes m/1.6 at about its velocity (0.968; with the
    /// right mass 0.982, the rest is the sample hold and the damping term's b·v̂), and a heavier
    /// plant is over-reported (1.3 times as heavy: 1.092).
    #[test]
    fn mass_error_sets_the_fast_gain() {
        let m = 300.0;
        let design = fast_gain(0.6 * m, m);
        let lighter = fast_gain(0.6 * m, m / crate::control::bench::VELOCITY_MODEL_WEIGHT);
        let exact = fast_gain(m, m);
        let heavier = fast_gain(1.3 * m, m);
        println!("fast gain: design mass {design:.3}, m/1.6 {lighter:.3}, exact {exact:.3}, plant 1.3x {heavier:.3}");
        assert!(design < 0.9, "{design}");
        assert!(lighter > 0.95, "{lighter}");
        assert!((exact - 1.0).abs() < 0.03, "{exact}");
        assert!(heavier > 1.05, "{heavier}");
    }

    #[test]
    fn starts_at_rest_and_follows_a_ramp_exactly() {
        let mut est = VelocityEstimator::new(VelocityEstimatorParams::default()).unwrap();
        let v0 = est.step(1e-4, Vec2::new(0.01, -0.01));
        assert_eq!(v0, Vec2::zeros());
        for k in 1..5000 {
            let t = k as f64 * 1e-4;
            let v = est.step(1e-4, Vec2::new(0.01 + 0.05 * t, -0.01 - 0.02 * t));
            if k > 1000 {
                assert!((v - Vec2::new(0.05, -0.02)).norm() < 1e-9, "{k}: {v:?}");
            }
        }
        assert!(VelocityEstimator::new(VelocityEstimatorParams {
            bandwidth: -1.0,
            ..Default::default()
        })
        .is_err());
    }
}
