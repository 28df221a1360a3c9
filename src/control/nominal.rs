//! Nominal actuator parameters: what a controller believes about the plant (eq. 2, 15, 16).

use crate::params::HydraulicParams;

/// The nominal model of one actuator that a controller designs with. Never the plant's truth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NominalActuator {
    /// Lumped moving mass m_i (kg) of eq. (2); the `paper` preset uses Table 2's link masses
    /// (3.347 kg, 1.498 kg, [reading 4](crate::readings)).
    pub mass: f64,
    /// Nominal hydraulic parameters (Table 1).
    pub hydraulics: HydraulicParams,
}

impl NominalActuator {
    /// The disturbance in the plant's convention d_i = F_L,i/m_i (m/s², m_i = [`Self::mass`], the
    /// lumped mass of eq. 2) from an observer that designs with another mass `model_mass` (kg):
    /// its estimate `d_model` (m/s², load per model mass) and its model acceleration `a_hat`
    /// (m/s², x̂̇_i2 of eq. 47). The load force is F̂_L = A_p·p_L − K·y − b·v − m_i·â =
    /// m'·d' + (m' − m_i)·â, so d = (m'·d' + (m' − m_i)·â)/m_i; with m' = m_i it is d' itself.
    #[inline]
    pub fn lumped_disturbance(&self, model_mass: f64, d_model: f64, a_hat: f64) -> f64 {
        (model_mass * d_model + (model_mass - self.mass) * a_hat) / self.mass
    }

    /// The paper's nominal actuator `i` (0: shoulder, 1: elbow): Table 1 hydraulics, Table 2 mass.
    pub fn paper(i: usize) -> Self {
        let arm = crate::params::ArmParams::default();
        Self {
            mass: if i == 0 {
                arm.upper_arm_mass
            } else {
                arm.forearm_mass
            },
            hydraulics: HydraulicParams::default(),
        }
    }
}
