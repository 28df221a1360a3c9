//! The arm as its two cylinders see it: one kinematic and inertial model, shared by the plant and
//! by the controllers' nominal (equivalent-mass) model.
//!
//! * [`arm`] — the 2-DOF arm of Table 2 in joint space, M(θ)·θ̈ + C(θ,θ̇)·θ̇ + G(θ) = τ.
//! * [`geometry`] — the triangle mounts mapping cylinder positions y onto joint angles θ, with
//!   the moment arms r_i = dL_i/dθ_i (τ_i = r_i·F_i).
//! * [`ArmModel`] — the two together in cylinder space, with R = diag(r_1, r_2), θ̇ = R⁻¹·ẏ and
//!   ÿ = R·θ̈ + Ṙ·θ̇:
//!
//! ```text
//!   N(y)   = R⁻¹·M(θ)·R⁻¹                              reflected inertia (kg)
//!   b(y,ẏ) = R⁻¹·(C(θ,θ̇)·θ̇ + G(θ) − M(θ)·R⁻¹·Ṙ·θ̇)       bias force (N)
//!   F      = N·ÿ + b                                   the force the arm needs on the rods
//! ```
//!
//! The plant integrates `(m_rod·I + N)·ÿ = F_net − b` (coupled load model) and applies `F` of the
//! demanded motion (paper load model); the controllers design with the diagonal of `m_rod + N`
//! (the equivalent mass, see `control::equivalent_mass`). Each side builds its own [`ArmModel`]
//! from its own parameters (the plant's truth, the controller's nominal values): the code is
//! shared, the parameters are not.
//!
//! Every evaluation goes through the mounts' law-of-cosines kernels (one square root per mount,
//! no inverse trigonometric function); the test below checks N against the kinetic energy of
//! the bodies computed from their positions alone.

pub mod arm;
pub mod geometry;

pub use arm::{Arm, ArmTerms};
pub use geometry::{CylinderMount, MountGeometry};

use crate::params::ArmParams;
use crate::types::Vec2;
use geometry::{MountEval, MountKernel};
use nalgebra::Matrix2;

/// The arm's dynamics seen through the two cylinder mounts (see the module docs). `Copy`, no
/// heap: built once from the parameters, evaluated at every sample or right-hand side.
#[derive(Clone, Copy, Debug)]
pub struct ArmModel {
    arm: Arm,
    mounts: [MountKernel; 2],
}

/// The cylinder-space terms at one state (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderTerms {
    /// Reflected inertia N(y) = R⁻¹·M·R⁻¹ (kg), without the rods' own masses.
    pub inertia: Matrix2<f64>,
    /// Bias force b = R⁻¹·(C·θ̇ + G − M·R⁻¹·Ṙ·θ̇) (N).
    pub bias: Vec2,
}

impl ArmModel {
    /// The model of the arm `arm` (Table 2) on the mounts `geometry`.
    pub fn new(arm: &ArmParams, geometry: &MountGeometry) -> Self {
        Self {
            arm: Arm::new(arm),
            mounts: [
                MountKernel::new(&geometry.mounts[0]),
                MountKernel::new(&geometry.mounts[1]),
            ],
        }
    }

    /// The joint-space dynamics.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    #[inline]
    fn mounts_at(&self, y: &Vec2) -> [MountEval; 2] {
        [self.mounts[0].eval(y[0]), self.mounts[1].eval(y[1])]
    }

    #[inline]
    fn joint_terms(&self, e: &[MountEval; 2], theta_dot: Vec2) -> ArmTerms {
        self.arm.terms_trig(
            e[0].cos_theta,
            e[0].sin_theta,
            e[1].cos_theta,
            e[1].sin_theta,
            theta_dot,
        )
    }

    /// R⁻¹·M·R⁻¹ from M and the moment arms' inverses, written out so that N is exactly symmetric.
    #[inline]
    fn reflect(m: &Matrix2<f64>, ir0: f64, ir1: f64) -> Matrix2<f64> {
        Matrix2::new(
            m[(0, 0)] * ir0 * ir0,
            m[(0, 1)] * ir0 * ir1,
            m[(1, 0)] * ir0 * ir1,
            m[(1, 1)] * ir1 * ir1,
        )
    }

    /// The reflected inertia N(y) = R⁻¹·M(θ(y))·R⁻¹ (kg) at cylinder positions `y` (m). Its
    /// diagonal plus the rod masses is the equivalent mass each cylinder drives; it varies
    /// several-fold over the stroke.
    #[inline]
    pub fn reflected_inertia(&self, y: &Vec2) -> Matrix2<f64> {
        let e = self.mounts_at(y);
        let m = self.joint_terms(&e, Vec2::zeros()).mass;
        Self::reflect(&m, 1.0 / e[0].r, 1.0 / e[1].r)
    }

    /// N(y) and the bias force b(y, ẏ) at cylinder positions `y` (m) and velocities `v` (m/s).
    #[inline]
    pub fn cylinder_terms(&self, y: &Vec2, v: &Vec2) -> CylinderTerms {
        let e = self.mounts_at(y);
        let dth = Vec2::new(v[0] / e[0].r, v[1] / e[1].r);
        let t = self.joint_terms(&e, dth);
        // R⁻¹·Ṙ·θ̇ with ṙ_i = (dr_i/dθ_i)·θ̇_i.
        let q = Vec2::new(
            e[0].dr * dth[0] * dth[0] / e[0].r,
            e[1].dr * dth[1] * dth[1] / e[1].r,
        );
        let bias = t.coriolis + t.gravity - t.mass * q;
        let (ir0, ir1) = (1.0 / e[0].r, 1.0 / e[1].r);
        CylinderTerms {
            inertia: Self::reflect(&t.mass, ir0, ir1),
            bias: Vec2::new(bias[0] * ir0, bias[1] * ir1),
        }
    }

    /// The forces F = R⁻¹·τ (N) the arm needs on the rods to move along positions `y` (m),
    /// velocities `v` (m/s) and accelerations `a` (m/s²): the inverse dynamics
    /// τ = M·θ̈ + C·θ̇ + G with θ̇ = R⁻¹·ẏ and θ̈ = R⁻¹·(ÿ − Ṙ·θ̇).
    #[inline]
    pub fn cylinder_forces(&self, y: &Vec2, v: &Vec2, a: &Vec2) -> Vec2 {
        let e = self.mounts_at(y);
        let mut dth = Vec2::zeros();
        let mut ddth = Vec2::zeros();
        for i in 0..2 {
            dth[i] = v[i] / e[i].r;
            ddth[i] = (a[i] - e[i].dr * dth[i] * dth[i]) / e[i].r;
        }
        let t = self.joint_terms(&e, dth);
        let tau = t.mass * ddth + t.coriolis + t.gravity;
        Vec2::new(tau[0] / e[0].r, tau[1] / e[1].r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Joint angle of `mount` at cylinder position `y`, found by bisection on the pin-to-pin
    /// distance of the two pins placed in the plane: the rod pin at radius a on the ray at angle
    /// φ from the barrel pin's ray (radius c), φ = φ_mid + θ − θ_mid, with φ_mid from the
    /// mid-stroke length. Uses neither the closed-form inverse nor the moment arm.
    fn angle_by_bisection(mount: &CylinderMount, y: f64) -> f64 {
        let (a, c) = (mount.rod_pin_radius, mount.barrel_pin_radius);
        let distance = |phi: f64| ((a * phi.cos() - c).powi(2) + (a * phi.sin()).powi(2)).sqrt();
        // The distance rises monotonically from c − a (φ = 0) to c + a (φ = π).
        let pin_angle = |length: f64| {
            let (mut lo, mut hi) = (0.0, std::f64::consts::PI);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if distance(mid) < length {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        mount.mid_angle + pin_angle(mount.mid_length + y) - pin_angle(mount.mid_length)
    }

    /// The kinetic energy (J) of the arm's bodies at cylinder positions `y` moving with `v`,
    /// from the bodies' positions alone: each body's centroid velocity and angular rate by
    /// central differences in time of the positions along y + v·t, and T = Σ ½·m·|ṗ|² + ½·I_c·ω²
    /// with the centroidal inertias from Table 2 (inertias about the joints minus m·d²). The
    /// forearm and the disc are two bodies: the disc a point mass on the forearm axis at
    /// sqrt((I2f − I2)/m_f) from the elbow.
    fn kinetic_energy_from_positions(p: &ArmParams, g: &MountGeometry, y: Vec2, v: Vec2) -> f64 {
        let disc = ((p.forearm_with_load_inertia - p.forearm_inertia) / p.disc_mass).sqrt();
        // (centroid positions of upper arm, forearm, disc; link angles) at time t
        let bodies = |t: f64| {
            let yt = y + v * t;
            let th1 = angle_by_bisection(&g.mounts[0], yt[0]);
            let th12 = th1 + angle_by_bisection(&g.mounts[1], yt[1]);
            let ray = |angle: f64, length: f64| Vec2::new(angle.cos(), angle.sin()) * length;
            let elbow = ray(th1, p.upper_arm_length);
            let upper = ray(th1 + p.upper_arm_centroid_angle, p.upper_arm_centroid);
            let fore = elbow + ray(th12, p.forearm_centroid);
            let disc_at = elbow + ray(th12, disc);
            ([upper, fore, disc_at], [th1, th12])
        };
        let h = 1e-6;
        let (ahead, behind) = (bodies(h), bodies(-h));
        let rate = |k: usize| (ahead.1[k] - behind.1[k]) / (2.0 * h);
        let speed2 = |k: usize| ((ahead.0[k] - behind.0[k]) / (2.0 * h)).norm_squared();
        let upper_c = p.upper_arm_inertia - p.upper_arm_mass * p.upper_arm_centroid.powi(2);
        let fore_c = p.forearm_inertia - p.forearm_mass * p.forearm_centroid.powi(2);
        0.5 * (p.upper_arm_mass * speed2(0) + upper_c * rate(0).powi(2))
            + 0.5 * (p.forearm_mass * speed2(1) + fore_c * rate(1).powi(2))
            + 0.5 * p.disc_mass * speed2(2)
    }

    /// T = ½·ẏᵀ·N(y)·ẏ: N from the kinetic energy of the moving bodies, by polarisation
    /// (N_ii = 2·T(e_i), N_12 = T(e_1 + e_2) − T(e_1) − T(e_2)), against the model's N, over the
    /// whole stroke of both cylinders (±32 mm) and for a second, different arm and mount.
    #[test]
    fn reflected_inertia_equals_the_kinetic_energy_of_the_bodies() {
        let mut other = ArmParams {
            upper_arm_mass: 5.0,
            forearm_mass: 2.2,
            disc_mass: 0.7,
            upper_arm_inertia: 0.21,
            forearm_inertia: 0.041,
            forearm_with_load_inertia: 0.063,
            upper_arm_length: 0.41,
            upper_arm_centroid: 0.18,
            forearm_centroid: 0.11,
            ..ArmParams::default()
        };
        other.upper_arm_centroid_angle = -0.2;
        let mut other_mount = MountGeometry::default();
        other_mount.mounts[0].rod_pin_radius = 0.05;
        other_mount.mounts[1].mid_angle = -1.2;
        for (p, g) in [
            (ArmParams::default(), MountGeometry::default()),
            (other, other_mount),
        ] {
            let model = ArmModel::new(&p, &g);
            for (a, b) in [(-32, 29), (0, 0), (17, -23), (32, -32), (-8, 12)] {
                let y = Vec2::new(a as f64, b as f64) * 1e-3;
                let t = |v: Vec2| kinetic_energy_from_positions(&p, &g, y, v);
                let (e1, e2) = (Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0));
                let n = model.reflected_inertia(&y);
                let from_energy = Matrix2::new(
                    2.0 * t(e1),
                    t(e1 + e2) - t(e1) - t(e2),
                    t(e1 + e2) - t(e1) - t(e2),
                    2.0 * t(e2),
                );
                let err = (n - from_energy).amax() / n.amax();
                assert!(err < 1e-7, "y = {y}: model {n} vs energy {from_energy}");
                assert_eq!(n, n.transpose(), "exactly symmetric");
            }
        }
    }

    /// The bias force and the inverse dynamics are consistent with N: F = N·ÿ + b, and the
    /// joint-space dynamics mapped through the moment arms give the same force.
    #[test]
    fn cylinder_forces_are_the_inverse_of_the_cylinder_terms() {
        let p = ArmParams::default();
        let g = MountGeometry::default();
        let model = ArmModel::new(&p, &g);
        let (y, v, a) = (
            Vec2::new(0.012, -0.021),
            Vec2::new(0.09, -0.17),
            Vec2::new(-1.3, 2.4),
        );
        let t = model.cylinder_terms(&y, &v);
        let f = model.cylinder_forces(&y, &v, &a);
        assert!((t.inertia * a + t.bias - f).amax() < 1e-9 * f.amax());
        assert_eq!(t.inertia, model.reflected_inertia(&y));
        // joint space: θ, θ̇, θ̈ from the closed-form geometry, τ = M·θ̈ + C·θ̇ + G, F = τ/r
        let th = g.joint_angles(y);
        let r = g.moment_arms(th);
        let dr = g.moment_arm_slopes(th);
        let dth = v.component_div(&r);
        let ddth = (a - dr.component_mul(&dth).component_mul(&dth)).component_div(&r);
        let tau = model.arm().inverse_dynamics(th, dth, ddth);
        assert!((tau.component_div(&r) - f).amax() < 1e-9 * f.amax());
    }
}
