//! One servo-valve + cylinder actuator, eq. (2): the valve's orifice flow, the load-pressure
//! dynamics and the end-stop contact. The mechanical side (what mass the piston drives) is the
//! load model's business, see [`super::Plant`].

use crate::params::HydraulicParams;

/// Signed square root of a pressure drop with a C¹ linearised core.
///
/// Outside |Δp| ≥ Δp_t it is exactly sign(Δp)·sqrt(|Δp|), the orifice law. Inside, the odd cubic
/// sqrt(Δp_t)·(5/4·ξ − 1/4·ξ³), ξ = Δp/Δp_t, matches value and slope at ±Δp_t and has the finite
/// slope 1.25/sqrt(Δp_t) at zero (the true root's is infinite, which would make the pressure
/// equation infinitely stiff whenever p_L approaches p_s). A negative drop (p_L beyond p_s on the
/// metering side) drives flow back into the supply, as a real valve without check valves does,
/// and nothing negative ever goes under a square root.
#[inline]
pub fn signed_root(dp: f64, transition: f64) -> f64 {
    let a = dp.abs();
    if a >= transition {
        a.sqrt().copysign(dp)
    } else {
        let xi = dp / transition;
        transition.sqrt() * xi * (1.25 - 0.25 * xi * xi)
    }
}

/// Valve flow Q = k_q·x_v·sqrt(p_s − sgn(x_v)·p_L) (m³/s) of eq. (2), with the guarded root
/// [`signed_root`]. At x_v = 0 both branches give Q = 0, so Q is continuous in x_v.
#[inline]
pub fn valve_flow(kq: f64, ps: f64, xv: f64, pl: f64, transition: f64) -> f64 {
    let dp = if xv >= 0.0 { ps - pl } else { ps + pl };
    kq * xv * signed_root(dp, transition)
}

/// The inverse of [`valve_flow`]: the spool opening x_v (m) that passes the flow `q` (m³/s)
/// against the load pressure `pl` (Pa), or ±infinity when no opening can (the metering side's
/// pressure drop p_s ∓ p_L is not positive: a valve cannot push flow into a pressure above the
/// supply's). Exact: `valve_flow(kq, ps, spool_for_flow(kq, ps, q, pl, t), pl, t) == q` to
/// rounding wherever the result is finite.
#[inline]
pub fn spool_for_flow(kq: f64, ps: f64, q: f64, pl: f64, transition: f64) -> f64 {
    if q == 0.0 {
        return 0.0;
    }
    // The opening has the flow's sign wherever the drop is positive.
    let dp = if q > 0.0 { ps - pl } else { ps + pl };
    if dp <= 0.0 {
        return f64::INFINITY.copysign(q);
    }
    q / (kq * signed_root(dp, transition))
}

/// Penetration over which the stop's damping ramps in (m). The contact force is then continuous
/// at first touch (a damping force switching on at full strength would be a force step that an
/// explicit integrator resolves badly).
pub const END_STOP_DAMPING_RAMP: f64 = 1e-4;

/// End-stop contact force (N, positive pushing towards extension) at position `y` (m) and
/// velocity `v` (m/s): a one-sided spring-damper outside ±`limit`, which only ever pushes back
/// (it never pulls the rod into the stop when it leaves fast).
#[inline]
pub fn end_stop_force(y: f64, v: f64, limit: f64, stiffness: f64, damping: f64) -> f64 {
    if y > limit {
        let d = y - limit;
        let f = stiffness * d + damping * (d / END_STOP_DAMPING_RAMP).min(1.0) * v;
        -(f.max(0.0))
    } else if y < -limit {
        let d = -limit - y;
        let f = stiffness * d - damping * (d / END_STOP_DAMPING_RAMP).min(1.0) * v;
        f.max(0.0)
    } else {
        0.0
    }
}

/// One actuator's parameters with the constants derived from them once, for every
/// right-hand-side evaluation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ActuatorKernel {
    /// Table 1 parameters.
    pub h: HydraulicParams,
    /// Flow coefficient k_q (m³/s per m of spool per √Pa).
    pub kq: f64,
    /// 4β_e/V_t (Pa/m³).
    pub ce: f64,
    /// 1/T_sv (1/s).
    pub inv_tsv: f64,
}

impl ActuatorKernel {
    pub(crate) fn new(h: &HydraulicParams) -> Self {
        Self {
            h: *h,
            kq: h.flow_coefficient(),
            ce: h.compliance_factor(),
            inv_tsv: 1.0 / h.valve_time_constant,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_root_is_c1_and_exact_outside() {
        let t = 1e5;
        assert_eq!(signed_root(4e6, t), 2000.0);
        assert_eq!(signed_root(-4e6, t), -2000.0);
        let eps = 1e-3;
        let (lo, hi) = (signed_root(t - eps, t), signed_root(t + eps, t));
        assert!((hi - lo).abs() < 1e-5);
        let slope_in = (signed_root(t - eps, t) - signed_root(t - 3.0 * eps, t)) / (2.0 * eps);
        let slope_out = 0.5 / t.sqrt();
        assert!((slope_in - slope_out).abs() < 1e-6);
        assert_eq!(signed_root(0.0, t), 0.0);
    }

    #[test]
    fn spool_for_flow_inverts_valve_flow() {
        let (kq, ps, t) = (1.75e-5, 40e5, 1e5);
        for (xv, pl) in [
            (2e-3, 12e5),
            (-3.1e-3, 12e5),
            (4e-4, -30e5),
            (-1e-3, -39.5e5),
            (1e-3, 39.5e5),
        ] {
            let q = valve_flow(kq, ps, xv, pl, t);
            let back = spool_for_flow(kq, ps, q, pl, t);
            assert!((back - xv).abs() < 1e-15, "{xv} {pl}: {back}");
        }
        assert_eq!(spool_for_flow(kq, ps, 0.0, 1e6, t), 0.0);
        // Flow into a pressure at or above the supply's: no opening passes it.
        assert_eq!(spool_for_flow(kq, ps, 1e-5, 41e5, t), f64::INFINITY);
        assert_eq!(spool_for_flow(kq, ps, -1e-5, -40e5, t), f64::NEG_INFINITY);
    }

    #[test]
    fn end_stop_only_pushes_back() {
        // Inside the range: nothing.
        assert_eq!(end_stop_force(0.01, 1.0, 0.032, 1e7, 2e4), 0.0);
        // Upper stop, penetrating: pushes back (negative).
        assert!(end_stop_force(0.0321, 0.1, 0.032, 1e7, 2e4) < 0.0);
        // Upper stop, leaving fast: never pulls.
        assert_eq!(end_stop_force(0.03201, -10.0, 0.032, 1e7, 2e4), 0.0);
        // Lower stop mirrors.
        assert!(end_stop_force(-0.0321, -0.1, 0.032, 1e7, 2e4) > 0.0);
        assert_eq!(end_stop_force(-0.03201, 10.0, 0.032, 1e7, 2e4), 0.0);
    }
}
