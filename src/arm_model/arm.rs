//! The 2-DOF arm in the vertical plane (Table 2): Lagrange dynamics M(θ)·θ̈ + C(θ,θ̇)·θ̇ + G(θ) = τ.
//!
//! Coordinates: θ1 is the absolute upper-arm angle from the horizontal (positive lifting), θ2 the
//! forearm angle relative to the upper arm (same sense); τ1, τ2 are the torques of the shoulder
//! and elbow cylinders on these coordinates (virtual work: τ_i = r_i·F_i, see
//! [`super::geometry`]).
//!
//! Bodies:
//! * Upper arm: mass m1, inertia I1 about the shoulder, centroid at P1Pm1 from the shoulder,
//!   rotated by the eccentric angle ε_m1 from the shoulder–elbow line (towards +θ1).
//! * Forearm with the disc load, treated as one rigid body about the elbow: mass m2 + m_f,
//!   inertia I2f (Table 2's "forearm around the elbow including load"), first moment
//!   m2·P2Pm2 + m_f·l_f. The disc sits on the forearm axis at l_f = sqrt((I2f − I2)/m_f) from the
//!   elbow (0.1185 m with Table 2), i.e. the inertia the disc adds is read as that of a point mass;
//!   its own centroidal inertia is inside I2f.
//!
//! With J1 = I1, J2 = I2f, m2' = m2 + m_f, s1 = m1·P1Pm1, s2 = m2·P2Pm2 + m_f·l_f, l1 = P1P2:
//!
//! ```text
//! M11 = J1 + m2'·l1² + J2 + 2·s2·l1·cos θ2     M12 = M21 = J2 + s2·l1·cos θ2     M22 = J2
//! C·θ̇ = h·(−(2·θ̇1·θ̇2 + θ̇2²), θ̇1²),  h = s2·l1·sin θ2
//! G1 = g·(s1·cos(θ1 + ε) + m2'·l1·cos θ1 + s2·cos(θ1 + θ2)),   G2 = g·s2·cos(θ1 + θ2)
//! ```
//!
//! The potential energy is g·(s1·sin(θ1+ε) + m2'·l1·sin θ1 + s2·sin(θ1+θ2)).

use crate::params::ArmParams;
use crate::types::Vec2;
use nalgebra::Matrix2;

/// The arm's dynamic constants, derived once from [`ArmParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm {
    j1: f64,
    j2: f64,
    m2t_l1_sq: f64,
    s1: f64,
    s2_l1: f64,
    m2t_l1: f64,
    s2: f64,
    cos_eps: f64,
    sin_eps: f64,
    g: f64,
}

/// The terms of the equation of motion at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmTerms {
    /// Mass matrix M(θ) (kg·m²).
    pub mass: Matrix2<f64>,
    /// Coriolis and centrifugal torques C(θ,θ̇)·θ̇ (N·m).
    pub coriolis: Vec2,
    /// Gravity torques G(θ) (N·m).
    pub gravity: Vec2,
}

impl Arm {
    /// Derives the constants. Requires I2f ≥ I2 and m_f ≥ 0 (checked by the plant's validation;
    /// otherwise the disc is put at the elbow).
    pub fn new(p: &ArmParams) -> Self {
        let m2t = p.forearm_mass + p.disc_mass;
        let l1 = p.upper_arm_length;
        let s2 = p.forearm_mass * p.forearm_centroid + p.disc_mass * Self::disc_distance(p);
        Self {
            j1: p.upper_arm_inertia,
            j2: p.forearm_with_load_inertia,
            m2t_l1_sq: m2t * l1 * l1,
            s1: p.upper_arm_mass * p.upper_arm_centroid,
            s2_l1: s2 * l1,
            m2t_l1: m2t * l1,
            s2,
            cos_eps: p.upper_arm_centroid_angle.cos(),
            sin_eps: p.upper_arm_centroid_angle.sin(),
            g: p.gravity,
        }
    }

    /// Distance l_f (m) of the disc load from the elbow: sqrt((I2f − I2)/m_f), 0 if undefined.
    pub fn disc_distance(p: &ArmParams) -> f64 {
        let d = p.forearm_with_load_inertia - p.forearm_inertia;
        if p.disc_mass > 0.0 && d > 0.0 {
            (d / p.disc_mass).sqrt()
        } else {
            0.0
        }
    }

    /// All terms from the cosines and sines of θ1, θ2 (the plant's hot path has them already).
    #[inline]
    pub(crate) fn terms_trig(&self, c1: f64, s1: f64, c2: f64, s2: f64, dth: Vec2) -> ArmTerms {
        let k = self.s2_l1 * c2;
        let m12 = self.j2 + k;
        let mass = Matrix2::new(
            self.j1 + self.m2t_l1_sq + self.j2 + 2.0 * k,
            m12,
            m12,
            self.j2,
        );
        let h = self.s2_l1 * s2;
        let coriolis = Vec2::new(-h * dth[1] * (2.0 * dth[0] + dth[1]), h * dth[0] * dth[0]);
        let c1e = c1 * self.cos_eps - s1 * self.sin_eps;
        let c12 = c1 * c2 - s1 * s2;
        let g2 = self.g * self.s2 * c12;
        let gravity = Vec2::new(self.g * (self.s1 * c1e + self.m2t_l1 * c1) + g2, g2);
        ArmTerms {
            mass,
            coriolis,
            gravity,
        }
    }

    /// M(θ), C(θ,θ̇)·θ̇ and G(θ) at joint angles `theta` (rad) and rates `theta_dot` (rad/s).
    pub fn terms(&self, theta: Vec2, theta_dot: Vec2) -> ArmTerms {
        let (s1, c1) = theta[0].sin_cos();
        let (s2, c2) = theta[1].sin_cos();
        self.terms_trig(c1, s1, c2, s2, theta_dot)
    }

    /// Mass matrix M(θ) (kg·m²).
    pub fn mass_matrix(&self, theta: Vec2) -> Matrix2<f64> {
        self.terms(theta, Vec2::zeros()).mass
    }

    /// Gravity torques G(θ) (N·m).
    pub fn gravity(&self, theta: Vec2) -> Vec2 {
        self.terms(theta, Vec2::zeros()).gravity
    }

    /// Joint torques τ = M·θ̈ + C·θ̇ + G (N·m) that produce the motion (θ, θ̇, θ̈).
    pub fn inverse_dynamics(&self, theta: Vec2, theta_dot: Vec2, theta_ddot: Vec2) -> Vec2 {
        let t = self.terms(theta, theta_dot);
        t.mass * theta_ddot + t.coriolis + t.gravity
    }

    /// Joint accelerations θ̈ = M⁻¹·(τ − C·θ̇ − G) (rad/s²) under joint torques `tau` (N·m).
    pub fn forward_dynamics(&self, theta: Vec2, theta_dot: Vec2, tau: Vec2) -> Vec2 {
        let t = self.terms(theta, theta_dot);
        solve2(&t.mass, &(tau - t.coriolis - t.gravity))
    }

    /// Kinetic energy ½·θ̇ᵀ·M(θ)·θ̇ (J).
    pub fn kinetic_energy(&self, theta: Vec2, theta_dot: Vec2) -> f64 {
        0.5 * theta_dot.dot(&(self.mass_matrix(theta) * theta_dot))
    }

    /// Gravitational potential energy (J), zero with both links horizontal along +x and ε = 0.
    pub fn potential_energy(&self, theta: Vec2) -> f64 {
        let (a, b) = (theta[0], theta[0] + theta[1]);
        let s1e = a.sin() * self.cos_eps + a.cos() * self.sin_eps;
        self.g * (self.s1 * s1e + self.m2t_l1 * a.sin() + self.s2 * b.sin())
    }
}

/// Solves the 2×2 system A·x = b in closed form (Cramer's rule; A is a symmetric positive-definite
/// mass matrix wherever this is used, so the determinant is positive).
#[inline]
pub(crate) fn solve2(a: &Matrix2<f64>, b: &Vec2) -> Vec2 {
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    Vec2::new(
        (a[(1, 1)] * b[0] - a[(0, 1)] * b[1]) / det,
        (a[(0, 0)] * b[1] - a[(1, 0)] * b[0]) / det,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// G must be the gradient of the potential energy and M the Hessian of the kinetic energy
    /// in θ̇; the Coriolis term must match d/dt(∂T/∂θ̇) − ∂T/∂θ evaluated by finite differences.
    #[test]
    fn lagrange_terms_are_consistent() {
        let arm = Arm::new(&ArmParams::default());
        let th = Vec2::new(0.3, -1.2);
        let dth = Vec2::new(0.7, -1.9);
        let h = 1e-6;
        let t = arm.terms(th, dth);
        for i in 0..2 {
            let mut e = Vec2::zeros();
            e[i] = h;
            let dv = (arm.potential_energy(th + e) - arm.potential_energy(th - e)) / (2.0 * h);
            assert!((dv - t.gravity[i]).abs() < 1e-6, "G{i}");
        }
        // C·θ̇ = Ṁ·θ̇ − ∂T/∂θ.
        let mdot = (arm.mass_matrix(th + dth * h) - arm.mass_matrix(th - dth * h)) / (2.0 * h);
        let mut dtdq = Vec2::zeros();
        for i in 0..2 {
            let mut e = Vec2::zeros();
            e[i] = h;
            dtdq[i] =
                (arm.kinetic_energy(th + e, dth) - arm.kinetic_energy(th - e, dth)) / (2.0 * h);
        }
        let c = mdot * dth - dtdq;
        assert!((c - t.coriolis).norm() < 1e-6, "{c} vs {}", t.coriolis);
        let tau = Vec2::new(3.0, -1.0);
        let acc = arm.forward_dynamics(th, dth, tau);
        assert!((arm.inverse_dynamics(th, dth, acc) - tau).norm() < 1e-10);
    }

    #[test]
    fn disc_distance_from_table2() {
        let l = Arm::disc_distance(&ArmParams::default());
        assert!((l - 0.1185).abs() < 1e-3);
    }
}
