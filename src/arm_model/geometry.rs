//! Cylinder-to-joint mount geometry: how a cylinder position y maps onto a joint angle θ.
//!
//! The paper gives no geometry ([reading 5](crate::readings)). The one adopted is a triangle mount: the
//! cylinder's rod pin sits on one link at radius `a` from the joint, its barrel pin on the other
//! link at radius `c`, and the pin-to-pin length is, by the law of cosines,
//!
//! ```text
//!     L(φ) = sqrt(a² + c² − 2·a·c·cos φ),        φ = φ_mid + (θ − θ_mid)
//! ```
//!
//! where φ is the angle at the joint between the two pin rays and θ_mid the joint angle at
//! mid-stroke (where L = L_mid). Positions are measured from mid-stroke: y = L − L_mid.
//! Extension always increases the joint angle (dL/dθ > 0), so the moment arm
//!
//! ```text
//!     r(θ) = dL/dθ = a·c·sin φ / L,     dr/dθ = (a·c·cos φ − r²) / L
//! ```
//!
//! is positive. A cylinder force F (N, positive extending) puts the torque τ = r·F on its joint.
//!
//! **Dead points.** r vanishes where the cylinder lines up with the rod-pin ray, at L = c ∓ a.
//! A first sketch (a ≈ 35 mm, c ≈ 250 mm, perpendicular at mid-stroke) puts the lower
//! dead point only 32.5 mm below mid-stroke, i.e. *at* a ±32 mm end stop. The default therefore
//! takes a = 40 mm, c = 250 mm and L_mid = c = 250 mm: the dead points sit at y = ±40 mm, which is
//! the 80 mm stroke of the bench's UG1511R25/16-80 cylinders, 8 mm beyond the ±32 mm end stops.
//! Between the stops the moment arm stays within 22.6 mm (+32 mm) … 39.9 mm (mid-stroke)
//! … 25.7 mm (−32 mm); over the ±29 mm demand range it stays above 26 mm, and the joint sweeps
//! about 93°. [`CylinderMount::validate_range`] checks that a given stop range stays clear of
//! the dead points.

use crate::types::Vec2;

/// Geometry of one triangle cylinder mount (see the module docs). SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderMount {
    /// Distance a from the joint to the rod pin (m). Default 0.040.
    pub rod_pin_radius: f64,
    /// Distance c from the joint to the barrel pin (m). Default 0.250.
    pub barrel_pin_radius: f64,
    /// Pin-to-pin length L_mid at mid-stroke, y = 0 (m). Default 0.250.
    pub mid_length: f64,
    /// Joint angle θ_mid at mid-stroke (rad).
    pub mid_angle: f64,
}

impl CylinderMount {
    /// The default mount with joint angle `mid_angle` (rad) at mid-stroke.
    pub fn with_mid_angle(mid_angle: f64) -> Self {
        Self {
            rod_pin_radius: 0.040,
            barrel_pin_radius: 0.250,
            mid_length: 0.250,
            mid_angle,
        }
    }

    /// cos φ for a pin-to-pin length `l` (m), clamped to the geometrically reachable [−1, 1].
    #[inline]
    fn cos_phi_of_length(&self, l: f64) -> f64 {
        let (a, c) = (self.rod_pin_radius, self.barrel_pin_radius);
        ((a * a + c * c - l * l) / (2.0 * a * c)).clamp(-1.0, 1.0)
    }

    /// The pin angle φ_mid (rad) at mid-stroke.
    pub fn mid_pin_angle(&self) -> f64 {
        self.cos_phi_of_length(self.mid_length).acos()
    }

    /// Pin angle φ (rad) at joint angle `theta` (rad).
    #[inline]
    fn pin_angle(&self, theta: f64) -> f64 {
        self.mid_pin_angle() + (theta - self.mid_angle)
    }

    /// Pin-to-pin length L(θ) (m).
    pub fn length(&self, theta: f64) -> f64 {
        let (a, c) = (self.rod_pin_radius, self.barrel_pin_radius);
        (a * a + c * c - 2.0 * a * c * self.pin_angle(theta).cos())
            .max(0.0)
            .sqrt()
    }

    /// Cylinder position y(θ) = L(θ) − L_mid (m).
    pub fn position(&self, theta: f64) -> f64 {
        self.length(theta) - self.mid_length
    }

    /// Joint angle θ(y) (rad), the closed-form inverse of [`Self::position`] (law of cosines).
    /// Lengths beyond the dead points (outside c − a … c + a) are clamped onto them.
    pub fn joint_angle(&self, y: f64) -> f64 {
        let phi = self.cos_phi_of_length(self.mid_length + y).acos();
        self.mid_angle + (phi - self.mid_pin_angle())
    }

    /// Moment arm r(θ) = dL/dθ (m).
    pub fn moment_arm(&self, theta: f64) -> f64 {
        let (a, c) = (self.rod_pin_radius, self.barrel_pin_radius);
        a * c * self.pin_angle(theta).sin() / self.length(theta)
    }

    /// Slope of the moment arm dr/dθ = d²L/dθ² (m/rad).
    pub fn moment_arm_slope(&self, theta: f64) -> f64 {
        let (a, c) = (self.rod_pin_radius, self.barrel_pin_radius);
        let l = self.length(theta);
        let r = a * c * self.pin_angle(theta).sin() / l;
        (a * c * self.pin_angle(theta).cos() - r * r) / l
    }

    /// Positions (m) of the two dead points, where the moment arm vanishes: (c − a − L_mid,
    /// c + a − L_mid).
    pub fn dead_points(&self) -> (f64, f64) {
        let (a, c) = (self.rod_pin_radius, self.barrel_pin_radius);
        (c - a - self.mid_length, c + a - self.mid_length)
    }

    /// Checks the mount itself: positive radii, a < c, mid-stroke strictly between the dead points.
    pub fn validate(&self) -> Result<(), String> {
        let (a, c, l) = (self.rod_pin_radius, self.barrel_pin_radius, self.mid_length);
        if !(a.is_finite() && c.is_finite() && l.is_finite() && self.mid_angle.is_finite()) {
            return Err("mount geometry must be finite".into());
        }
        if !(a > 0.0 && c > a) {
            return Err(format!(
                "mount geometry needs 0 < rod_pin_radius < barrel_pin_radius (got a = {a} m, c = {c} m)"
            ));
        }
        if !(l > c - a && l < c + a) {
            return Err(format!(
                "mid-stroke length {l} m must lie strictly between the dead points {} m and {} m",
                c - a,
                c + a
            ));
        }
        Ok(())
    }

    /// Checks that the moment arm stays at least `min_fraction`·a over the whole position range
    /// [`lower`, `upper`] (m). r(L) rises to its maximum a (cylinder perpendicular to the rod-pin
    /// ray) and falls again, so checking the two ends suffices.
    pub fn validate_range(&self, lower: f64, upper: f64, min_fraction: f64) -> Result<(), String> {
        self.validate()?;
        let (d_lo, d_hi) = self.dead_points();
        if !(lower > d_lo && upper < d_hi) {
            return Err(format!(
                "position range [{lower}, {upper}] m reaches a dead point of the mount ({d_lo} m, {d_hi} m)"
            ));
        }
        let r_min = min_fraction * self.rod_pin_radius;
        for y in [lower, upper] {
            let r = self.moment_arm(self.joint_angle(y));
            if r < r_min {
                return Err(format!(
                    "moment arm {:.2} mm at y = {:.1} mm is below {:.2} mm: the mount is too close to a dead point",
                    r * 1e3,
                    y * 1e3,
                    r_min * 1e3
                ));
            }
        }
        Ok(())
    }
}

/// One [`CylinderMount`] field of actuator `$n` as a parameter of `$config` at `c.$path.<field>`:
/// the mounts' catalogue (names, units, meanings, ranges) for the plant and the controllers'
/// nominal mounts alike; `$note` is appended to the description.
macro_rules! mount_parameter {
    ($config:ty, $n:literal, $note:literal, rod_pin_radius, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . rod_pin_radius], concat!("rod_pin_radius", $n), "m",
            concat!("Joint to rod pin distance a of the triangle mount (default 40 mm) (actuator ", $n, ")", $note), (1e-3, 1.0))
    };
    ($config:ty, $n:literal, $note:literal, barrel_pin_radius, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . barrel_pin_radius], concat!("barrel_pin_radius", $n), "m",
            concat!("Joint to barrel pin distance c of the triangle mount (default 250 mm) (actuator ", $n, ")", $note), (1e-3, 10.0))
    };
    ($config:ty, $n:literal, $note:literal, mid_length, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . mid_length], concat!("cylinder_mid_length", $n), "m",
            concat!("Pin-to-pin cylinder length L_mid at mid-stroke y = 0 (default 250 mm) (actuator ", $n, ")", $note), (1e-3, 10.0))
    };
    ($config:ty, $n:literal, $note:literal, mid_angle, $($path:tt)+) => {
        $crate::types::param_spec!($config, [$($path)+ . mid_angle], concat!("joint_angle_mid", $n), "rad",
            concat!("Joint angle at mid-stroke (shoulder: absolute, 0 = horizontal; elbow: relative, -pi/2 = forearm hanging) (actuator ", $n, ")", $note),
            (-std::f64::consts::TAU, std::f64::consts::TAU))
    };
}
pub(crate) use mount_parameter;

/// The two cylinder mounts of the arm: index 0 drives the shoulder (absolute upper-arm angle θ1,
/// measured from the horizontal, positive lifting), index 1 the elbow (relative angle θ2 of the
/// forearm to the upper arm, same sense).
///
/// Default posture at mid-stroke ([reading 5](crate::readings)): upper arm horizontal (θ1 = 0), forearm
/// hanging vertically (θ2 = −π/2, so the absolute forearm angle θ1 + θ2 = −π/2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MountGeometry {
    /// Shoulder (0) and elbow (1) mounts.
    pub mounts: [CylinderMount; 2],
}

impl Default for MountGeometry {
    fn default() -> Self {
        Self {
            mounts: [
                CylinderMount::with_mid_angle(0.0),
                CylinderMount::with_mid_angle(-std::f64::consts::FRAC_PI_2),
            ],
        }
    }
}

impl MountGeometry {
    /// Joint angles θ = (θ1 absolute shoulder, θ2 relative elbow) (rad) at cylinder positions `y` (m).
    pub fn joint_angles(&self, y: Vec2) -> Vec2 {
        Vec2::new(
            self.mounts[0].joint_angle(y[0]),
            self.mounts[1].joint_angle(y[1]),
        )
    }

    /// Cylinder positions y (m) at joint angles `theta` (rad).
    pub fn positions(&self, theta: Vec2) -> Vec2 {
        Vec2::new(
            self.mounts[0].position(theta[0]),
            self.mounts[1].position(theta[1]),
        )
    }

    /// Moment arms r_i = dL_i/dθ_i (m) at joint angles `theta` (rad).
    pub fn moment_arms(&self, theta: Vec2) -> Vec2 {
        Vec2::new(
            self.mounts[0].moment_arm(theta[0]),
            self.mounts[1].moment_arm(theta[1]),
        )
    }

    /// Slopes dr_i/dθ_i (m/rad) at joint angles `theta` (rad); ṙ_i = (dr_i/dθ_i)·θ̇_i.
    pub fn moment_arm_slopes(&self, theta: Vec2) -> Vec2 {
        Vec2::new(
            self.mounts[0].moment_arm_slope(theta[0]),
            self.mounts[1].moment_arm_slope(theta[1]),
        )
    }

    /// Joint rates θ̇ = R⁻¹·ẏ (rad/s) at cylinder positions `y` (m) and velocities `v` (m/s).
    pub fn joint_rates(&self, y: Vec2, v: Vec2) -> Vec2 {
        let r = self.moment_arms(self.joint_angles(y));
        Vec2::new(v[0] / r[0], v[1] / r[1])
    }
}

/// Per-mount constants for the plant's hot path: every trigonometric function of θ is obtained
/// from cos φ by the law of cosines and angle addition, so one evaluation costs a square root and
/// a few products (no acos/sin/cos).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MountKernel {
    a: f64,
    c: f64,
    ac: f64,
    a2c2: f64,
    mid_length: f64,
    /// cos and sin of δ = φ_mid − θ_mid, so that θ = φ − δ.
    cos_d: f64,
    sin_d: f64,
}

/// What the plant needs of one mount at a given cylinder position.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MountEval {
    pub cos_theta: f64,
    pub sin_theta: f64,
    /// Moment arm r (m).
    pub r: f64,
    /// dr/dθ (m/rad).
    pub dr: f64,
}

/// Keeps sin φ away from zero if a state ever passes a dead point (which validation and the end
/// stops prevent): the result is then wrong but finite, and the plant's divergence check sees it.
const MIN_SIN_PHI: f64 = 1e-6;

impl MountKernel {
    pub(crate) fn new(m: &CylinderMount) -> Self {
        let (a, c) = (m.rod_pin_radius, m.barrel_pin_radius);
        let d = m.mid_pin_angle() - m.mid_angle;
        Self {
            a,
            c,
            ac: a * c,
            a2c2: a * a + c * c,
            mid_length: m.mid_length,
            cos_d: d.cos(),
            sin_d: d.sin(),
        }
    }

    #[inline]
    pub(crate) fn eval(&self, y: f64) -> MountEval {
        let l = self.mid_length + y;
        let cos_phi = ((self.a2c2 - l * l) / (2.0 * self.ac)).clamp(-1.0, 1.0);
        let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt().max(MIN_SIN_PHI);
        let l = l.max(self.c - self.a);
        let r = self.ac * sin_phi / l;
        let dr = (self.ac * cos_phi - r * r) / l;
        MountEval {
            cos_theta: cos_phi * self.cos_d + sin_phi * self.sin_d,
            sin_theta: sin_phi * self.cos_d - cos_phi * self.sin_d,
            r,
            dr,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_and_derivatives_are_consistent() {
        let g = MountGeometry::default();
        for m in g.mounts {
            for k in -32..=32 {
                let y = k as f64 * 1e-3;
                let th = m.joint_angle(y);
                assert!((m.position(th) - y).abs() < 1e-12, "inverse at y = {y}");
                let h = 1e-6;
                let r_fd = (m.length(th + h) - m.length(th - h)) / (2.0 * h);
                assert!((m.moment_arm(th) - r_fd).abs() < 1e-8);
                let dr_fd = (m.moment_arm(th + h) - m.moment_arm(th - h)) / (2.0 * h);
                assert!((m.moment_arm_slope(th) - dr_fd).abs() < 1e-6);
                let e = MountKernel::new(&m).eval(y);
                assert!((e.cos_theta - th.cos()).abs() < 1e-12);
                assert!((e.sin_theta - th.sin()).abs() < 1e-12);
                assert!((e.r - m.moment_arm(th)).abs() < 1e-12);
                assert!((e.dr - m.moment_arm_slope(th)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn default_mount_matches_documented_levels() {
        let m = MountGeometry::default().mounts[0];
        let r = |y: f64| m.moment_arm(m.joint_angle(y));
        assert!((r(0.0) - 0.0399).abs() < 2e-4);
        assert!((r(0.032) - 0.0226).abs() < 2e-4);
        assert!((r(-0.032) - 0.0257).abs() < 2e-4);
        let sweep = (m.joint_angle(0.029) - m.joint_angle(-0.029)).to_degrees();
        assert!((sweep - 93.0).abs() < 1.0, "sweep {sweep}");
        assert!(m.validate_range(-0.032, 0.032, 0.5).is_ok());
        // The first sketch (a = 35 mm, perpendicular at mid-stroke) is too close at −32 mm.
        let narrow = CylinderMount {
            rod_pin_radius: 0.035,
            mid_length: (0.25f64 * 0.25 - 0.035 * 0.035).sqrt(),
            ..m
        };
        assert!(narrow.validate_range(-0.032, 0.032, 0.25).is_err());
    }
}
