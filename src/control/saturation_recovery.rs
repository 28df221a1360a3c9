//! Recovery from a stretch at the valve limit: a reference governor that lets the tracking law
//! give up the demand while the valve cannot follow it and brings it back without overshoot.
//!
//! # Why
//!
//! Where the plant needs more than the valve's voltage (`eha::plant::inverse`), any controller
//! falls behind (the capacity bound of the lab's `eha_lab::robustness`). The backstepping law then sees the
//! whole lag as tracking error: α_i1 = ẏ_d − k_i1·z_i1 asks for the lag back at k_i1 = 80 1/s on
//! top of the demand's velocity, the rail builds that velocity, and at the next turn of the
//! demand the valve has no authority left to brake it: on the Monte Carlo plant mc33 (case 2) the
//! shoulder, 2.3 mm behind after the stretch (bound 2.1 mm), overshot by 5.6 mm and rang twice.
//!
//! # What (per actuator, the command-governor form of command-filtered backstepping: Farrell,
//! Polycarpou, Sharma, Dong, IEEE TAC 54(6), 2009, where the compensating signal ξ removes from
//! the tracking error what the magnitude limit made unreachable)
//!
//! The law tracks y_r = y_d + ξ with ẏ_r = ẏ_d + ξ̇ and ÿ_r = ÿ_d + ξ̈:
//!
//! * **capture**: once the law's command has been on the rail for `saturation_recovery_delay`
//!   t_c without a break, in the direction that closes the gap to the demand (the valve doing
//!   all it can; on the rail the other way, e.g. braking, the law keeps the demand), ξ = y − y_d
//!   and ξ̇ = ξ̈ = 0 at every sample: the position lag the valve cannot close is taken out of the
//!   law's error (no k_i1·z_i1 to wind up on), the velocity and acceleration of the demand are
//!   kept (the law still matches the demand's motion as well as the rail allows). Capturing the
//!   velocity deficit as well (ξ̇ = v − ẏ_d) made the law hold the plant's slower velocity and
//!   brake it with the demand's deceleration: measured 22 mm on the rated_flow × 0.8 corner;
//! * **release**: at the first sample whose previous command was off the rail (or on it the
//!   other way), ξ returns to 0 as the critically damped ξ̈ = −ω²·ξ − 2ω·ξ̇ (ω =
//!   `saturation_recovery_bandwidth`), exactly discretised; from ξ̇ = 0 that is
//!   ξ(t) = ξ_0·(1 + ω·t)·e^{−ωt}, monotone: the reference rejoins the demand without crossing it,
//!   99 % of the way in 6.6/ω.
//!
//! A rail touch shorter than t_c (sensor noise on a plant near the limit) changes nothing. With
//! ω = 0 the governor is off and the demand passes through. It sits between the start-up ramp-in
//! and the law (`super::any`), touches neither the gains nor the observers (which integrate the
//! residuals of measured signals with the applied voltage, and need no anti-windup), and
//! allocates nothing.

use super::{ControlOutput, ControllerKind, Preset};
use crate::tunables::tunables;
use crate::types::{Demand, StateVisitor, Vec2, VisitState};

tunables! {
    /// The governor's settings (the controller FMU's `saturation_recovery_*` parameters). The
    /// `bench` preset's for the backstepping laws (why: [`crate::control::bench`]; measured by
    /// `eha-robustness`); off otherwise.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct SaturationRecoveryParams, presets(preset: Preset, kind: ControllerKind) {
        /// Bandwidth omega of the saturation-recovery reference governor: after the valve command
        /// has been on the rail towards the demand for saturation_recovery_delay, the law tracks
        /// the plant's own position (with the demand's velocity and acceleration), and once off
        /// the rail the offset xi returns to 0 as xi'' = -omega^2 xi - 2 omega xi' without
        /// crossing it (0: off; bench: {bench} for CDOB/HDOB, {bench:flatness_pidob} for the other
        /// laws)
        ///
        /// The governor serves the backstepping laws; the flatness law integrates its error
        /// conditionally (anti-windup of its own) and got worse with it (bench, case 2, 10 kHz,
        /// Monte Carlo: stable 92.5 → 83 %).
        #[fmu("saturation_recovery_bandwidth", "rad/s", 0.0, 1e6)]
        #[preset(Bench if matches!(kind, CdobBackstepping | HdobBackstepping) => 20.0, _ => 0.0)]
        pub bandwidth: f64,
        /// Time the valve command must stay on the rail before the saturation-recovery governor
        /// captures the reference (shorter rail touches, e.g. from sensor noise, change nothing)
        #[fmu("saturation_recovery_delay", "s", 0.0, 1e3)]
        #[preset(Bench if matches!(kind, CdobBackstepping | HdobBackstepping) => 0.01, _ => 0.0)]
        pub delay: f64,
        /// Longest sampling period at which the saturation-recovery governor works; at longer
        /// periods the demand passes through (0: every period; bench: {bench}, i.e. 10 kHz and
        /// 1 kHz; a loop that limit-cycles puts the valve on the rail in stints the governor
        /// cannot tell from a stretch the valve cannot follow)
        ///
        /// A limit cycle puts the valve on the rail in ~10 ms stints: before the velocity
        /// estimator assumed the lighter mass (`bench::VELOCITY_MODEL_WEIGHT`) and the DSC filters
        /// two sampling periods, the 1 kHz loop did so on feasible plants and the governor raised
        /// the feasible Monte Carlo p95 there from 0.42 to 0.67 mm, so it was off at 1 kHz
        /// (2e-4 s); without those limit cycles it changes no feasible plant's p95 or worst
        /// (0.221 / 0.330 mm) and takes the 1 kHz Monte Carlo from 196 to 200 stable plants
        /// (measured by `eha-robustness`, see `target/robustness/report.md`).
        #[fmu("saturation_recovery_max_period", "s", 0.0, 1e3)]
        #[preset(Bench if matches!(kind, CdobBackstepping | HdobBackstepping) => 1e-3, _ => 0.0)]
        pub max_period: f64,
    }
}

impl SaturationRecoveryParams {
    /// Off: the demand passes through.
    pub const OFF: Self = Self {
        bandwidth: 0.0,
        delay: 0.0,
        max_period: 0.0,
    };
}

/// One actuator's governor state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Channel {
    /// ξ (m).
    offset: f64,
    /// ξ̇ (m/s).
    rate: f64,
    /// How long the command has been on the rail without a break (s).
    saturated_for: f64,
    /// Whether the previous command was on the rail.
    saturated: bool,
    /// The sign of the previous command (+1, −1, 0).
    direction: f64,
}

/// The reference governor of the module docs, both actuators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SaturationRecovery {
    params: SaturationRecoveryParams,
    channels: [Channel; 2],
}

impl SaturationRecovery {
    /// The governor with `params`; `None` if it is off (ω not positive and finite).
    pub fn new(params: SaturationRecoveryParams) -> Option<Self> {
        (params.bandwidth.is_finite() && params.bandwidth > 0.0).then_some(Self {
            params,
            channels: [Channel::default(); 2],
        })
    }

    /// The reference to track at this sample, `elapsed` (s) after the previous one: `demand`
    /// plus the offset ξ (module docs); `position` is the measured position (m).
    pub fn apply(&mut self, elapsed: f64, position: &Vec2, demand: &Demand) -> Demand {
        let h = if elapsed.is_finite() && elapsed > 0.0 {
            elapsed
        } else {
            0.0
        };
        let w = self.params.bandwidth;
        let mut out = *demand;
        if self.params.max_period > 0.0 && h > self.params.max_period {
            self.channels = [Channel::default(); 2];
            return out;
        }
        for (i, c) in self.channels.iter_mut().enumerate() {
            c.saturated_for = if c.saturated {
                c.saturated_for + h
            } else {
                0.0
            };
            // On the rail towards the demand: the valve does all it can to close the gap.
            let closing = c.direction * (demand.position[i] - position[i]) > 0.0;
            let acceleration = if c.saturated && closing && c.saturated_for >= self.params.delay {
                c.offset = position[i] - demand.position[i];
                c.rate = 0.0;
                0.0
            } else {
                // ξ(t) = e^{−ωt}·(ξ0 + (ξ̇0 + ω·ξ0)·t), exact over the period.
                let decay = (-w * h).exp();
                let slope = c.rate + w * c.offset;
                c.offset = decay * (c.offset + slope * h);
                c.rate = decay * (c.rate - w * h * slope);
                -w * w * c.offset - 2.0 * w * c.rate
            };
            out.position[i] += c.offset;
            out.velocity[i] += c.rate;
            out.acceleration[i] += acceleration;
        }
        out
    }

    /// Records whether the law's command `out` was on the rail (for the next sample).
    pub fn record(&mut self, out: &ControlOutput) {
        for (i, c) in self.channels.iter_mut().enumerate() {
            c.saturated = out.saturated[i];
            c.direction = if out.voltage[i] > 0.0 {
                1.0
            } else if out.voltage[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
        }
    }

    /// The offsets ξ (m) in use.
    pub fn offset(&self) -> Vec2 {
        Vec2::new(self.channels[0].offset, self.channels[1].offset)
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.channels = [Channel::default(); 2];
    }
}

impl VisitState for SaturationRecovery {
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        for c in &mut self.channels {
            v.real(&mut c.offset);
            v.real(&mut c.rate);
            v.real(&mut c.saturated_for);
            c.saturated.visit_state(v);
            v.real(&mut c.direction);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law's output on the rail at +10 V where `saturated`, else at 1 V.
    fn output(saturated: [bool; 2]) -> ControlOutput {
        ControlOutput {
            saturated,
            voltage: Vec2::new(
                if saturated[0] { 10.0 } else { 1.0 },
                if saturated[1] { 10.0 } else { 1.0 },
            ),
            ..ControlOutput::default()
        }
    }

    /// A rail touch shorter than the delay changes nothing; a longer one, towards the demand,
    /// captures the plant's position (not its velocity); on the rail away from the demand
    /// nothing is captured; after release the offset returns to 0 monotonically, with the
    /// reference's derivatives those of its own position.
    #[test]
    fn captures_on_the_rail_and_returns_without_overshoot() {
        let (h, w) = (1e-4, 20.0);
        let mut g = SaturationRecovery::new(SaturationRecoveryParams {
            bandwidth: w,
            delay: 2e-3,
            max_period: 2e-4,
        })
        .unwrap();
        assert!(SaturationRecovery::new(SaturationRecoveryParams::OFF).is_none());
        let demand = Demand {
            velocity: Vec2::new(0.1, 0.0),
            acceleration: Vec2::new(1.0, 0.0),
            ..Demand::default()
        };
        let behind = Vec2::new(-2e-3, 1e-6);
        // 1 ms on the rail: not captured.
        for _ in 0..10 {
            g.record(&output([true, false]));
            assert_eq!(g.apply(h, &behind, &demand), demand);
        }
        // On the rail (+10 V) but ahead of the demand: not captured.
        for _ in 0..30 {
            g.record(&output([true, false]));
            assert_eq!(g.apply(h, &-behind, &demand), demand);
        }
        // 3 ms on the rail towards the demand: captured from 2 ms on.
        g.record(&output([false, false]));
        g.apply(h, &behind, &demand);
        let mut captured = demand;
        for _ in 0..30 {
            g.record(&output([true, false]));
            captured = g.apply(h, &behind, &demand);
        }
        assert_eq!(captured.position[0], behind[0]);
        assert_eq!(captured.velocity, demand.velocity);
        assert_eq!(captured.acceleration, demand.acceleration);
        assert_eq!(captured.position[1], 0.0);
        // Released 2 mm behind: back monotonically, 99 % within 6.6/ω.
        let n = ((6.64 / w) / h).ceil() as usize;
        let mut path = vec![captured];
        for _ in 0..n {
            g.record(&output([false, false]));
            path.push(g.apply(h, &behind, &demand));
        }
        // ξ, ξ̇, ξ̈ of a path sample (the demand is constant).
        let xi = |r: &Demand| {
            (
                r.position[0] - demand.position[0],
                r.velocity[0] - demand.velocity[0],
                r.acceleration[0] - demand.acceleration[0],
            )
        };
        for k in 1..n {
            let ((a, a1, _), (b, b1, b2), (c, c1, _)) =
                (xi(&path[k - 1]), xi(&path[k]), xi(&path[k + 1]));
            assert!(b <= 0.0 && b >= a, "k = {k}: {a} {b}");
            if k > 1 {
                assert!(((c - a) / (2.0 * h) - b1).abs() < 1e-6, "k = {k}");
                assert!(((c1 - a1) / (2.0 * h) - b2).abs() < 1e-4, "k = {k}");
            }
        }
        assert!(g.offset()[0].abs() < 0.01 * 2e-3, "{:?}", g.offset());
        g.reset();
        assert_eq!(g.offset(), Vec2::zeros());
        // At a sampling period above max_period the demand passes through.
        for _ in 0..30 {
            g.record(&output([true, false]));
            assert_eq!(g.apply(1e-3, &behind, &demand), demand);
        }
    }
}
