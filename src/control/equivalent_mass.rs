//! The controller's model of the mass each cylinder drives ([readings 4 and 6](crate::readings), and the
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
use super::{ControllerKind, Preset};
use crate::arm_model::geometry::mount_parameter;
use crate::arm_model::{ArmModel, MountGeometry};
use crate::params::{arm_parameter, rod_mass_parameter, ArmParams, ROD_MASS};
use crate::tunables::tunables;
use crate::types::Vec2;

tunables! {
    /// The design-mass model (see the module docs). SI units. Presets: `paper` the lumped mass
    /// (w = 0); `coupled_arm` the equivalent mass with Table 2 and the default mount (w = 1);
    /// `bench` that with the observer on the nominal arm model
    /// ([`bench::OBSERVER_ARM_MODEL`](super::bench::OBSERVER_ARM_MODEL)).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct EquivalentMass, presets(preset: Preset, kind: ControllerKind) {
        /// Weight w of the equivalent mass m_rod,i + [R^-1 M R^-1]_ii in the design mass (0:
        /// lumped m_i as in the paper, 1: equivalent mass)
        #[fmu("arm_inertia_fraction", "1", 0.0, 1.0)]
        #[preset(Paper => 0.0, CoupledArm | Bench => 1.0)]
        pub arm_inertia_fraction: f64,
        /// Moving mass of each cylinder's rod and piston, m_rod,i (kg).
        #[fmu(rows [&[
            rod_mass_parameter!(EquivalentMass, "1", "; nominal value of the equivalent-mass model", rod_mass[0]),
            rod_mass_parameter!(EquivalentMass, "2", "; nominal value of the equivalent-mass model", rod_mass[1]),
        ]])]
        #[preset(_ => Vec2::new(ROD_MASS, ROD_MASS))]
        pub rod_mass: Vec2,
        /// Weight of the inertia coupling feed-forward [R^-1 M R^-1]_12 * y_ref_der2 of the other
        /// actuator in the backstepping model and observer (0: left to the observer)
        ///
        /// w_c ∈ [0, 1]: the feed-forward `w_c·N_ij(y)·ÿ_jd` (N) that the backstepping law and its
        /// observer add to actuator i's model (j ≠ i, ÿ_jd the other actuator's demanded
        /// acceleration).
        #[fmu("coupling_feedforward", "1", 0.0, 1.0)]
        #[preset(_ => 0.0)]
        pub coupling_feedforward: f64,
        /// Weight w_o of the off-diagonal reflected inertia [R^-1 M R^-1]_12 in the disturbance
        /// observer's model (eq. 47 on the 2x2 inertia [m_1, w_o*N_12; w_o*N_12, m_2]): the
        /// coupling N_12 times the other actuator's estimated acceleration is modelled instead of
        /// left to the observer (0: diagonal model; excludes coupling_feedforward)
        ///
        /// The observer then runs on `M_o(y) = diag(m_model) + w_o·N_12(y)·(1 − I)` instead of the
        /// diagonal alone (see [`super::backstepping`], "Coupled observer model"); 0 is the
        /// paper's structure.
        #[fmu("observer_coupling", "1", 0.0, 1.0)]
        #[preset(Bench => super::bench::OBSERVER_ARM_MODEL, _ => 0.0)]
        pub observer_coupling: f64,
        /// Weight w_b of the nominal arm's bias forces R^-1 (C dtheta + G - M R^-1 dR dtheta)
        /// (gravity, Coriolis, centrifugal; at the measured positions and the velocity in use) in
        /// the disturbance observer's model (0: left to the observer)
        ///
        /// The observer then only estimates what the nominal arm model does not explain; 0 is
        /// the paper's structure.
        #[fmu("observer_bias", "1", 0.0, 1.0)]
        #[preset(Bench => super::bench::OBSERVER_ARM_MODEL, _ => 0.0)]
        pub observer_bias: f64,
        /// Bandwidth of the low-pass on the observer's known coupling term (from the measured
        /// forces, observer_coupling > 0), which keeps the other actuator's pressure noise out of
        /// the pressure demand (0: unfiltered)
        ///
        /// A first-order low-pass on the known coupling part of the observer's residual (with
        /// `observer_coupling` or `observer_bias` > 0): that part is computed from the
        /// *measured* forces, and unfiltered the other actuator's pressure noise would reach the
        /// pressure demand through the off-diagonal inertia.
        #[fmu("observer_coupling_bandwidth", "rad/s", 0.0, 1e7)]
        #[preset(_ => DEFAULT_OBSERVER_COUPLING_BANDWIDTH)]
        pub observer_coupling_bandwidth: f64,
        /// Nominal arm parameters (Table 2).
        #[fmu(rows [&[
            arm_parameter!(EquivalentMass, "; nominal value of the equivalent-mass model", forearm_mass, arm),
            arm_parameter!(EquivalentMass, "; nominal value of the equivalent-mass model", disc_mass, arm),
            arm_parameter!(EquivalentMass, "; nominal value of the equivalent-mass model", upper_arm_inertia, arm),
            arm_parameter!(EquivalentMass, "; nominal value of the equivalent-mass model", forearm_inertia, arm),
            arm_parameter!(EquivalentMass, "; nominal value of the equivalent-mass model", forearm_with_load_inertia, arm),
            arm_parameter!(EquivalentMass, "; nominal value of the equivalent-mass model", upper_arm_length, arm),
            arm_parameter!(EquivalentMass, "; nominal value of the equivalent-mass model", forearm_centroid, arm),
        ]])]
        #[preset(_ => ArmParams::default())]
        pub arm: ArmParams,
        /// Nominal cylinder-to-joint mount geometry.
        #[fmu(rows [&[
            mount_parameter!(EquivalentMass, "1", "; nominal value of the equivalent-mass model", rod_pin_radius, geometry.mounts[0]),
            mount_parameter!(EquivalentMass, "1", "; nominal value of the equivalent-mass model", barrel_pin_radius, geometry.mounts[0]),
            mount_parameter!(EquivalentMass, "1", "; nominal value of the equivalent-mass model", mid_length, geometry.mounts[0]),
            mount_parameter!(EquivalentMass, "1", "; nominal value of the equivalent-mass model", mid_angle, geometry.mounts[0]),
            mount_parameter!(EquivalentMass, "2", "; nominal value of the equivalent-mass model", rod_pin_radius, geometry.mounts[1]),
            mount_parameter!(EquivalentMass, "2", "; nominal value of the equivalent-mass model", barrel_pin_radius, geometry.mounts[1]),
            mount_parameter!(EquivalentMass, "2", "; nominal value of the equivalent-mass model", mid_length, geometry.mounts[1]),
            mount_parameter!(EquivalentMass, "2", "; nominal value of the equivalent-mass model", mid_angle, geometry.mounts[1]),
        ]])]
        #[preset(_ => MountGeometry::default())]
        pub geometry: MountGeometry,
    }
}

impl EquivalentMass {
    /// The paper's lumped-mass model: w = 0.
    pub fn lumped() -> Self {
        Self::preset(Preset::Paper, ControllerKind::CdobBackstepping)
    }

    /// The equivalent-mass model with Table 2 and the default mount: w = 1.
    pub fn coupled_arm() -> Self {
        Self::preset(Preset::CoupledArm, ControllerKind::CdobBackstepping)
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
        let wo = self.observer_coupling;
        if !(0.0..=1.0).contains(&wo) {
            return Err(format!("observer_coupling = {wo} must lie in [0, 1]"));
        }
        let wb = self.observer_bias;
        if !(0.0..=1.0).contains(&wb) {
            return Err(format!("observer_bias = {wb} must lie in [0, 1]"));
        }
        if wc > 0.0 && wo > 0.0 {
            return Err(format!(
                "coupling_feedforward = {wc} and observer_coupling = {wo} model the same inertia \
                 coupling twice (on the demanded and on the estimated acceleration): set one of them to 0"
            ));
        }
        if w == 0.0 && wc == 0.0 && wo == 0.0 && wb == 0.0 {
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

/// Default of [`EquivalentMass::observer_coupling_bandwidth`] (rad/s).
pub const DEFAULT_OBSERVER_COUPLING_BANDWIDTH: f64 = 300.0;

/// What [`MassModel::evaluate`] gives at one posture (kg).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignInertia {
    /// The design masses m_model,i (kg).
    pub mass: Vec2,
    /// The coupling-feed-forward inertia w_c·N_12(y) (kg), on the demanded accelerations.
    pub feedforward_inertia: f64,
    /// The observer's off-diagonal inertia w_o·N_12(y) (kg), on the estimated accelerations.
    pub observer_inertia: f64,
    /// The observer's bias forces w_b·b(y, ẏ) (N).
    pub observer_bias: Vec2,
}

impl DesignInertia {
    /// The observer's 2×2 inertia `M_o = [m_1, w_o·N_12; w_o·N_12, m_2]` (kg).
    #[inline]
    pub fn observer_matrix(&self) -> Matrix2<f64> {
        Matrix2::new(
            self.mass[0],
            self.observer_inertia,
            self.observer_inertia,
            self.mass[1],
        )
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

    /// The design inertia at measured positions `y` (m) and velocities `v` (m/s), given the lumped
    /// masses in `nominal`. With w = w_c = w_o = w_b = 0 the geometry is not evaluated at all.
    #[inline]
    pub fn evaluate(&self, nominal: &[NominalActuator; 2], y: &Vec2, v: &Vec2) -> DesignInertia {
        let lumped = Vec2::new(nominal[0].mass, nominal[1].mass);
        let p = &self.params;
        let (w, wc, wo, wb) = (
            p.arm_inertia_fraction,
            p.coupling_feedforward,
            p.observer_coupling,
            p.observer_bias,
        );
        if w == 0.0 && wc == 0.0 && wo == 0.0 && wb == 0.0 {
            return DesignInertia {
                mass: lumped,
                feedforward_inertia: 0.0,
                observer_inertia: 0.0,
                observer_bias: Vec2::zeros(),
            };
        }
        let (n, bias) = if wb != 0.0 {
            let t = self.arm.cylinder_terms(y, v);
            (t.inertia, t.bias * wb)
        } else {
            (self.reflected_inertia(y), Vec2::zeros())
        };
        let eq = p.rod_mass + Vec2::new(n[(0, 0)], n[(1, 1)]);
        DesignInertia {
            mass: lumped * (1.0 - w) + eq * w,
            feedforward_inertia: wc * n[(0, 1)],
            observer_inertia: wo * n[(0, 1)],
            observer_bias: bias,
        }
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

    /// The observer-model weights lie in [0, 1], and the coupling is modelled once: on the
    /// demanded accelerations (feed-forward) or on the estimated ones (observer), not both.
    #[test]
    fn observer_model_weights_are_checked() {
        let ok = EquivalentMass {
            observer_coupling: 1.0,
            observer_bias: 1.0,
            ..EquivalentMass::coupled_arm()
        };
        assert_eq!(ok.validate(), Ok(()));
        for (wo, wb, wc, needle) in [
            (1.5, 0.0, 0.0, "observer_coupling"),
            (0.0, -0.1, 0.0, "observer_bias"),
            (1.0, 0.0, 0.5, "twice"),
        ] {
            let e = EquivalentMass {
                observer_coupling: wo,
                observer_bias: wb,
                coupling_feedforward: wc,
                ..EquivalentMass::coupled_arm()
            }
            .validate()
            .unwrap_err();
            assert!(e.contains(needle), "{e}");
        }
    }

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
        let mut po = p;
        po.coupling_feedforward = 0.0;
        po.observer_coupling = 0.25;
        let observer = MassModel::new(po);
        let model = MassModel::new(p);
        let full = MassModel::new(EquivalentMass::coupled_arm());
        for y in [
            Vec2::new(-0.029, 0.02),
            Vec2::zeros(),
            Vec2::new(0.011, -0.027),
        ] {
            let n = model.reflected_inertia(&y);
            let DesignInertia {
                mass: m,
                feedforward_inertia: c,
                observer_inertia: o,
                observer_bias: ob,
            } = model.evaluate(&nominal, &y, &Vec2::zeros());
            assert_eq!((o, ob), (0.0, Vec2::zeros()));
            let eo = observer.evaluate(&nominal, &y, &Vec2::zeros());
            assert_eq!(eo.mass, m);
            assert_eq!(
                (eo.feedforward_inertia, eo.observer_inertia),
                (0.0, 0.25 * n[(0, 1)])
            );
            let mo = eo.observer_matrix();
            assert_eq!(
                (mo[(0, 1)], mo[(1, 0)], mo[(1, 1)]),
                (eo.observer_inertia, eo.observer_inertia, m[1])
            );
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
