//! The controller's model of the mass each cylinder drives (README readings 4 and 6, and the
//! `coupled_arm` preset there).
//!
//! On the physically coupled arm the rods see the arm's inertia through the mount geometry: with the
//! moment arms `R = diag(r_1(θ_1), r_2(θ_2))` (θ̇ = R⁻¹·ẏ, τ = R·F) and the arm's mass matrix `M(θ)`,
//! the cylinder-space inertia is `N(y) = R⁻¹·M(θ)·R⁻¹` (kg). Its diagonal varies several-fold over
//! the stroke (210…960 kg on the shoulder, 28…66 kg on the elbow over the ±29 mm demand range with
//! Table 2 and the default mount; off-diagonal −41…184 kg, changing sign with the elbow posture),
//! against the lumped 3.347 kg / 1.498 kg of eq. (2). The design mass of each actuator is
//!
//! ```text
//!   m_model,i(y) = (1 − w)·m_i + w·(m_rod,i + N_ii(y)),
//! ```
//!
//! evaluated from the *measured* positions at every sample, where `m_i` is the lumped mass of eq. (2)
//! (Table 2), `m_rod,i` the cylinder's own moving mass and `w` the `arm_inertia_fraction`:
//! `w = 0` is the paper's lumped model (`paper` preset), `w = 1` the equivalent mass (`coupled_arm`
//! preset); values in between under-estimate the inertia on purpose. Whatever `N` leaves out, the
//! off-diagonal coupling `N_ij·ÿ_j`, the Coriolis and gravity loads and any model error, is left to
//! the disturbance observer.
//!
//! N is computed by the shared arm model [`crate::arm_model::ArmModel`] (the same code as the
//! plant's), built from nominal arm parameters and a nominal mount geometry of the controller's
//! own ([`ArmParams`], [`MountGeometry`]), never from the plant's instance.

use nalgebra::Matrix2;

use super::nominal::NominalActuator;
use crate::arm_model::{ArmModel, MountGeometry};
use crate::params::{ArmParams, ROD_MASS};
use crate::types::Vec2;

/// The design-mass model (see the module docs). SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquivalentMass {
    /// w ∈ [0, 1]: fraction of the equivalent mass in the design mass (1).
    pub arm_inertia_fraction: f64,
    /// Moving mass of each cylinder's rod and piston, m_rod,i (kg).
    pub rod_mass: Vec2,
    /// w_c ∈ [0, 1]: weight of the inertia coupling feed-forward `w_c·N_ij(y)·ÿ_jd` (N) that the
    /// backstepping law and its observer add to actuator i's model (j ≠ i, ÿ_jd the other
    /// actuator's demanded acceleration). 0 leaves the coupling to the observer.
    pub coupling_feedforward: f64,
    /// Nominal arm parameters (Table 2).
    pub arm: ArmParams,
    /// Nominal cylinder-to-joint mount geometry.
    pub geometry: MountGeometry,
}

impl EquivalentMass {
    /// The paper's lumped-mass model: w = 0.
    pub fn lumped() -> Self {
        Self {
            arm_inertia_fraction: 0.0,
            rod_mass: Vec2::new(ROD_MASS, ROD_MASS),
            coupling_feedforward: 0.0,
            arm: ArmParams::default(),
            geometry: MountGeometry::default(),
        }
    }

    /// The equivalent-mass model with Table 2 and the default mount: w = 1.
    pub fn coupled_arm() -> Self {
        Self {
            arm_inertia_fraction: 1.0,
            ..Self::lumped()
        }
    }

    /// Checks what the parameter table's ranges (checked by `ControllerConfig::validate` first)
    /// cannot: the weights in [0, 1] and, when the arm is used at all, the nominal arm's
    /// [`ArmParams::validate`] and a non-singular mount at mid-stroke.
    pub fn validate(&self) -> Result<(), String> {
        let w = self.arm_inertia_fraction;
        if !(0.0..=1.0).contains(&w) {
            return Err(format!("arm_inertia_fraction = {w} must lie in [0, 1]"));
        }
        let wc = self.coupling_feedforward;
        if !(0.0..=1.0).contains(&wc) {
            return Err(format!("coupling_feedforward = {wc} must lie in [0, 1]"));
        }
        if w == 0.0 && wc == 0.0 {
            return Ok(());
        }
        self.arm
            .validate()
            .map_err(|e| format!("nominal arm: {e}"))?;
        for (i, m) in self.geometry.mounts.iter().enumerate() {
            m.validate()
                .map_err(|e| format!("nominal mount {}: {e}", i + 1))?;
        }
        Ok(())
    }
}

/// An [`EquivalentMass`] prepared for evaluation at every sample: the parameters and the shared
/// [`ArmModel`] built from its nominal arm and mounts. A controller builds it from its
/// configuration and never changes it.
#[derive(Clone, Copy, Debug)]
pub struct MassModel {
    params: EquivalentMass,
    arm: ArmModel,
}

impl MassModel {
    /// Prepares `params`.
    pub fn new(params: EquivalentMass) -> Self {
        Self {
            params,
            arm: ArmModel::new(&params.arm, &params.geometry),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &EquivalentMass {
        &self.params
    }

    /// The cylinder-space inertia N(y) = R⁻¹·M(θ(y))·R⁻¹ (kg) at cylinder positions `y` (m), of
    /// the nominal arm on the nominal mounts.
    #[inline]
    pub fn reflected_inertia(&self, y: &Vec2) -> Matrix2<f64> {
        self.arm.reflected_inertia(y)
    }

    /// The design masses m_model,i (kg) and the coupling-feed-forward inertia w_c·N_12(y) (kg) at
    /// measured positions `y` (m), given the lumped masses in `nominal`. With w = w_c = 0 the
    /// geometry is not evaluated at all.
    #[inline]
    pub fn evaluate(&self, nominal: &[NominalActuator; 2], y: &Vec2) -> (Vec2, f64) {
        let lumped = Vec2::new(nominal[0].mass, nominal[1].mass);
        let (w, wc) = (
            self.params.arm_inertia_fraction,
            self.params.coupling_feedforward,
        );
        if w == 0.0 && wc == 0.0 {
            return (lumped, 0.0);
        }
        let n = self.reflected_inertia(y);
        let eq = self.params.rod_mass + Vec2::new(n[(0, 0)], n[(1, 1)]);
        (lumped * (1.0 - w) + eq * w, wc * n[(0, 1)])
    }

    /// The design masses m_model,i (kg) at measured positions `y` (m), given the lumped masses in
    /// `nominal`. With w = 0 the geometry is not evaluated at all.
    #[inline]
    pub fn model_mass(&self, nominal: &[NominalActuator; 2], y: &Vec2) -> Vec2 {
        let lumped = Vec2::new(nominal[0].mass, nominal[1].mass);
        let w = self.params.arm_inertia_fraction;
        if w == 0.0 {
            return lumped;
        }
        let n = self.reflected_inertia(y);
        let eq = self.params.rod_mass + Vec2::new(n[(0, 0)], n[(1, 1)]);
        lumped * (1.0 - w) + eq * w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equivalent_mass_levels_and_lumped_limit() {
        let e = MassModel::new(EquivalentMass::coupled_arm());
        let nominal = [NominalActuator::paper(0), NominalActuator::paper(1)];
        let mid = e.model_mass(&nominal, &Vec2::zeros());
        // shoulder: M11 ≈ 0.49 kg·m² over r ≈ 40 mm squared; elbow: I2f = 0.045 kg·m² over r².
        assert!(mid[0] > 250.0 && mid[0] < 400.0, "{mid}");
        assert!(mid[1] > 20.0 && mid[1] < 40.0, "{mid}");
        // The off-diagonal term changes sign with the elbow posture.
        let n_lo = e.reflected_inertia(&Vec2::new(0.0, -0.029))[(0, 1)];
        let n_hi = e.reflected_inertia(&Vec2::new(0.0, 0.029))[(0, 1)];
        assert!(n_lo * n_hi < 0.0, "{n_lo} {n_hi}");
        let lumped =
            MassModel::new(EquivalentMass::lumped()).model_mass(&nominal, &Vec2::new(0.01, -0.02));
        assert_eq!(lumped, Vec2::new(3.347, 1.498));
    }

    /// The weights mix the lumped and the equivalent mass linearly, and the coupling term is the
    /// weighted off-diagonal of N; `model_mass` is `evaluate`'s first half.
    #[test]
    fn weights_mix_lumped_and_equivalent_mass() {
        let nominal = [NominalActuator::paper(0), NominalActuator::paper(1)];
        let mut p = EquivalentMass::coupled_arm();
        p.coupling_feedforward = 0.5;
        p.arm_inertia_fraction = 0.7;
        let model = MassModel::new(p);
        let full = MassModel::new(EquivalentMass::coupled_arm());
        for y in [
            Vec2::new(-0.029, 0.02),
            Vec2::zeros(),
            Vec2::new(0.011, -0.027),
        ] {
            let n = model.reflected_inertia(&y);
            let (m, c) = model.evaluate(&nominal, &y);
            let eq = full.model_mass(&nominal, &y);
            let lumped = Vec2::new(nominal[0].mass, nominal[1].mass);
            assert!(
                (m - (lumped * 0.3 + eq * 0.7)).amax() < 1e-12 * eq.amax(),
                "{m} {eq}"
            );
            assert!(
                (eq - (p.rod_mass + Vec2::new(n[(0, 0)], n[(1, 1)]))).amax() < 1e-12 * eq.amax()
            );
            assert_eq!(c, 0.5 * n[(0, 1)]);
            assert_eq!(model.model_mass(&nominal, &y), m);
        }
    }
}
