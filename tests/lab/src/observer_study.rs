//! Does a model-based coupling term make the disturbance observer better than the decoupled one
//! when sensor noise limits its bandwidth? (issue 8, item 4; the binary `eha-observer`).
//!
//! Every run is the native closed loop of [`crate::sim`] with the `bench` preset on the nominal
//! coupled plant under realistic sensing ([`crate::robustness::config`]: 1 µm RMS position noise,
//! 1 µm quantum, 0.05 bar RMS pressure noise, velocity estimated), with the observer gain
//! `Kd_11 = Kd_22 = k_d` swept and the observer's structure one of [`ObserverVariant`]. The
//! backstepping gains, the stage observers and the velocity estimator stay the bench preset's.
//!
//! Two observer errors are measured ([`crate::sim::ActuatorMetrics`]):
//!
//! * RMS(δ̂ − δ), the observer's own quantity: δ_i = F_i/m_model,i − ẍ_i, the residual the
//!   equivalent-mass model leaves (the off-diagonal inertia `N_12·ẍ_j`, gravity, Coriolis, model
//!   error) per design mass, against the observer's estimate of it (coupling model included), which
//!   is what the law compensates in α_i2 (eq. 17/48);
//! * RMS(d̂ − d) in the plant's convention d_i = F_L,i/m_i (m_i the lumped link mass of eq. 2), the
//!   controller FMU's `d1_hat`/`d2_hat`. On the coupled arm `d̂_i − d_i = (δ̂_i − δ_i) +
//!   (1/m_i − 1/m_model,i)·(F̂_i − F_i)`: the second term is the measured force's error (0.05 bar
//!   on A_p, ×1/m_i), no observer state, and it sets a floor of about A_p·σ_p/m_i = 0.73 / 1.64 m/s²
//!   that no observer moves (measured: `target/observer/observer.md`).

use crate::robustness::{self, Perturbation};
use crate::sim::ClosedLoopConfig;
use eha::control::{ControllerConfig, ControllerKind};
use eha::types::DemandCase;
use nalgebra::Matrix2;

/// The observer's structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObserverVariant {
    /// The decoupled observer on the diagonal design mass (HDOB): Kd = diag(k_d, k_d).
    Hdob,
    /// The coupled observer of eq. (46): Kd = [k_d, k_d/10; −k_d/10, k_d] (the paper's and the
    /// bench preset's 1:10 ratio), on the diagonal design mass.
    Cdob,
    /// The decoupled gain on the observer's full 2×2 inertia (`observer_coupling = 1`): the
    /// coupling N_12·ẍ_j modelled with the other actuator's estimated acceleration.
    HdobCoupling,
    /// The coupled gain on the full 2×2 inertia.
    CdobCoupling,
    /// The decoupled gain with the coupling feed-forward on the *demanded* accelerations
    /// (`coupling_feedforward = 1`), for comparison.
    HdobFeedforward,
    /// The decoupled gain on the full arm model: 2×2 inertia and the arm's bias forces
    /// (`observer_coupling = observer_bias = 1`).
    HdobArm,
    /// The coupled gain on the full arm model.
    CdobArm,
}

impl ObserverVariant {
    /// Every variant, in table order.
    pub const ALL: [Self; 7] = [
        Self::Hdob,
        Self::Cdob,
        Self::HdobCoupling,
        Self::CdobCoupling,
        Self::HdobFeedforward,
        Self::HdobArm,
        Self::CdobArm,
    ];

    /// Command-line key.
    pub fn key(self) -> &'static str {
        match self {
            Self::Hdob => "hdob",
            Self::Cdob => "cdob",
            Self::HdobCoupling => "hdob-coupling",
            Self::CdobCoupling => "cdob-coupling",
            Self::HdobFeedforward => "hdob-ff",
            Self::HdobArm => "hdob-arm",
            Self::CdobArm => "cdob-arm",
        }
    }

    /// The variant of a [`Self::key`].
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.key() == key)
    }

    /// Table name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hdob => "HDOB",
            Self::Cdob => "CDOB",
            Self::HdobCoupling => "HDOB+coupling",
            Self::CdobCoupling => "CDOB+coupling",
            Self::HdobFeedforward => "HDOB+demand ff",
            Self::HdobArm => "HDOB+arm model",
            Self::CdobArm => "CDOB+arm model",
        }
    }

    /// The controller law it runs on.
    pub fn kind(self) -> ControllerKind {
        match self {
            Self::Hdob | Self::HdobCoupling | Self::HdobFeedforward | Self::HdobArm => {
                ControllerKind::HdobBackstepping
            }
            Self::Cdob | Self::CdobCoupling | Self::CdobArm => ControllerKind::CdobBackstepping,
        }
    }

    /// Whether the observer runs on the full 2×2 inertia.
    pub fn full_inertia(self) -> bool {
        matches!(
            self,
            Self::HdobCoupling | Self::CdobCoupling | Self::HdobArm | Self::CdobArm
        )
    }

    /// The bench preset's controller with this observer at gain `kd` (1/s).
    pub fn controller(self, kd: f64) -> ControllerConfig {
        let mut c = ControllerConfig::new(self.kind(), eha::control::Preset::Bench);
        c.backstepping.kd = Matrix2::new(kd, 0.1 * kd, -0.1 * kd, kd);
        c.mass_model.observer_coupling = if self.full_inertia() { 1.0 } else { 0.0 };
        c.mass_model.observer_bias = if matches!(self, Self::HdobArm | Self::CdobArm) {
            1.0
        } else {
            0.0
        };
        if self == Self::HdobFeedforward {
            c.mass_model.coupling_feedforward = 1.0;
        }
        c
    }
}

/// What the controller sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sensing {
    /// 1 µm / 0.05 bar RMS noise, 1 µm quantum, velocity estimated (the bench preset's setting).
    Realistic,
    /// Exact positions, pressures and velocities (`velocity_source = measured`): separates the
    /// observer's lag from its noise.
    Ideal,
}

/// Noise seed of the study (every variant and gain sees the same noise sequence).
pub const SEED: u64 = 0x0b5e_7e12;

/// The closed loop of one run: `variant` at gain `kd` (1/s), `case`, `rate_hz`, `duration` (s),
/// bench preset, the coupled plant perturbed by `plant` ([`robustness::nominal`] for the nominal
/// one), `sensing` (realistic: noise seed [`SEED`]). `Err` if the perturbation names a variable
/// the plant does not have.
pub fn config(
    variant: ObserverVariant,
    kd: f64,
    case: DemandCase,
    rate_hz: f64,
    duration: f64,
    sensing: Sensing,
    plant: &Perturbation,
) -> Result<ClosedLoopConfig, String> {
    let mut cfg = robustness::config(variant.kind(), case, rate_hz, plant, SEED, duration)?;
    cfg.controller = variant.controller(kd);
    if sensing == Sensing::Ideal {
        cfg.noise = None;
        cfg.controller.velocity_source = eha::control::VelocitySource::Measured;
    }
    Ok(cfg)
}
