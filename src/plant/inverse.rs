//! The plant run backwards: the inputs the *true* plant needs to follow a demand exactly
//! (inverse dynamics through the flat outputs y_1, y_2), and with them whether a demand is
//! feasible at all within the valve's voltage limit.
//!
//! The plant is differentially flat in the cylinder positions: every state and the input follow
//! from y_d and its derivatives up to the fourth. Per actuator, with the plant's own equations
//! (the arm of [`crate::arm_model`], eq. (2) of [`super`]):
//!
//! ```text
//! F_net = N(y_d)·ÿ_d + b(y_d, ẏ_d) + m_own·ÿ_d     the force the rods must exert (m_own: the rod
//!                                                  masses, coupled model; the lumped masses, paper model)
//! p_L   = (F_net + K·y_d + b_v·ẏ_d)/A_p            eq. (2), mechanics
//! Q     = ṗ_L/(4β_e/V_t) + A_p·ẏ_d + C_tl·p_L      eq. (2), load pressure
//! x_v   = Q/(k_q·√(p_s − sgn(Q)·p_L))              eq. (2), orifice (actuator::spool_for_flow)
//! u     = (T_sv·ẋ_v + x_v)/K_sv                    eq. (2), servo-valve
//! ```
//!
//! ṗ_L and ẋ_v are central differences on a uniform time grid (error O(h²): with the paper's
//! demands and h = 0.1 ms below 1e-5 of the signal, checked in the tests against the step
//! halved). The demand itself supplies y_d, ẏ_d, ÿ_d analytically. A required voltage beyond the
//! plant's `voltage_limit` means *no* controller can follow the demand there: the valve cannot
//! pass the flow. An infinite value means no opening can (the metering side's pressure drop is
//! not positive).

use super::actuator::{spool_for_flow, ActuatorKernel};
use super::{LoadModel, Plant, PlantConfig};
use crate::arm_model::ArmModel;
use crate::types::{restore_state, save_state, Demand, Vec2};

/// What the true plant needs at one instant to follow the demand exactly (SI).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RequiredInputs {
    /// Load pressures p_L,i (Pa).
    pub load_pressure: Vec2,
    /// Valve flows Q_i (m³/s).
    pub flow: Vec2,
    /// Spool positions x_v,i (m).
    pub spool_position: Vec2,
    /// Valve voltages u_i (V), not limited.
    pub voltage: Vec2,
}

/// Whether a demand is feasible over a time window: the required voltage against the limit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Feasibility {
    /// max|u_req,i| over the window (V); infinite where no spool opening passes the flow.
    pub peak_voltage: Vec2,
    /// Share of the window's grid points where |u_req,i| exceeds the voltage limit (%).
    pub over_limit_pct: Vec2,
    /// max|p_L,req,i| over the window (Pa).
    pub peak_pressure: Vec2,
}

impl Feasibility {
    /// The larger of the two actuators' peak required voltages (V).
    pub fn peak(&self) -> f64 {
        self.peak_voltage.amax()
    }

    /// Whether both actuators stay within `limit` (V) everywhere in the window.
    pub fn within(&self, limit: f64) -> bool {
        self.peak() <= limit
    }
}

/// The least tracking error the valve's voltage limit forces on a demand the true plant cannot
/// follow (see [`InversePlant::capacity_bound`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CapacityBound {
    /// Per actuator, the largest lag behind the demand (m) of the plant driven at full valve
    /// effort from the demand's own state at the onset of each stretch where it needs more than
    /// the voltage limit; 0 where it never does.
    pub max_error: Vec2,
    /// Per actuator, the number of such stretches (onsets while on the demand).
    pub stretches: [usize; 2],
    /// Per actuator, the longest time (s) from an onset until the full-effort plant is back on
    /// the demand (or the window ends).
    pub longest_behind: Vec2,
}

/// The plant's equations inverted (see the module docs). Built from the same parameters and the
/// same arm and actuator code as [`super::Plant`].
#[derive(Clone, Copy, Debug)]
pub struct InversePlant {
    cfg: PlantConfig,
    act: [ActuatorKernel; 2],
    arm: ArmModel,
    /// The mass the rod force accelerates besides the arm's reflected inertia (kg).
    own_mass: Vec2,
}

impl InversePlant {
    /// The inverse of the plant `cfg` describes. Err if the configuration is invalid.
    pub fn new(cfg: &PlantConfig) -> Result<Self, String> {
        cfg.validate()?;
        Ok(Self {
            cfg: *cfg,
            act: [
                ActuatorKernel::new(&cfg.hydraulics[0]),
                ActuatorKernel::new(&cfg.hydraulics[1]),
            ],
            arm: ArmModel::new(&cfg.arm, &cfg.geometry),
            own_mass: match cfg.load_model {
                LoadModel::Coupled => cfg.rod_mass,
                LoadModel::Paper => Vec2::new(cfg.arm.upper_arm_mass, cfg.arm.forearm_mass),
            },
        })
    }

    /// The load pressures (Pa) under which the plant moves exactly along `d` (positions,
    /// velocities, accelerations): the mechanics of eq. (2) with the arm's inverse dynamics.
    pub fn load_pressure(&self, d: &Demand) -> Vec2 {
        let arm = self
            .arm
            .cylinder_forces(&d.position, &d.velocity, &d.acceleration);
        Vec2::from_fn(|i, _| {
            let h = &self.act[i].h;
            let net = arm[i] + self.own_mass[i] * d.acceleration[i];
            (net + h.load_stiffness * d.position[i] + h.viscous_damping * d.velocity[i])
                / h.piston_area
        })
    }

    /// The required inputs on the grid t_k = `start` + k·`step`, k = 0 … n with t_n ≤ `end`,
    /// handed to `visit(t_k, inputs)` in time order. `demand(t)` gives y_d, ẏ_d, ÿ_d at t (it is
    /// also evaluated up to two steps outside the window, for the central differences).
    pub fn sweep(
        &self,
        demand: impl Fn(f64) -> Demand,
        start: f64,
        end: f64,
        step: f64,
        mut visit: impl FnMut(f64, &RequiredInputs),
    ) {
        assert!(
            step > 0.0 && end >= start,
            "a grid needs step > 0 and end ≥ start"
        );
        let n = ((end - start) / step + 1e-9).floor() as usize;
        let at = |k: isize| start + k as f64 * step;
        // p_L and ẏ_d on k = −2 … n + 2, then Q and x_v on k = −1 … n + 1, then u on 0 … n.
        let demands: Vec<Demand> = (-2..=n as isize + 2).map(|k| demand(at(k))).collect();
        let pressure: Vec<Vec2> = demands.iter().map(|d| self.load_pressure(d)).collect();
        let mut flow = Vec::with_capacity(n + 3);
        let mut spool = Vec::with_capacity(n + 3);
        for j in 1..pressure.len() - 1 {
            let p_dot = (pressure[j + 1] - pressure[j - 1]) / (2.0 * step);
            let (mut q, mut xv) = (Vec2::zeros(), Vec2::zeros());
            for i in 0..2 {
                let a = &self.act[i];
                let p = pressure[j][i];
                q[i] = p_dot[i] / a.ce
                    + a.h.piston_area * demands[j].velocity[i]
                    + a.h.leakage_coefficient * p;
                xv[i] = spool_for_flow(
                    a.kq,
                    a.h.supply_pressure,
                    q[i],
                    p,
                    self.cfg.valve_transition_pressure,
                );
            }
            flow.push(q);
            spool.push(xv);
        }
        for k in 0..=n {
            // spool[k + 1] is grid point k.
            let xv_dot = (spool[k + 2] - spool[k]) / (2.0 * step);
            let mut u = Vec2::zeros();
            for (i, a) in self.act.iter().enumerate() {
                u[i] = (a.h.valve_time_constant * xv_dot[i] + spool[k + 1][i]) / a.h.valve_gain;
                // No opening passes the flow here or next to here (an infinite spool, whose
                // differences are infinite or NaN): the voltage needed is unbounded.
                if !u[i].is_finite() {
                    u[i] = f64::INFINITY;
                }
            }
            visit(
                at(k as isize),
                &RequiredInputs {
                    load_pressure: pressure[k + 2],
                    flow: flow[k + 1],
                    spool_position: spool[k + 1],
                    voltage: u,
                },
            );
        }
    }

    /// Peak required voltage and the share of time above the plant's voltage limit over
    /// [`start`, `end`] on a grid of `step` (s); see [`Self::sweep`].
    pub fn feasibility(
        &self,
        demand: impl Fn(f64) -> Demand,
        start: f64,
        end: f64,
        step: f64,
    ) -> Feasibility {
        let limit = self.cfg.voltage_limit;
        let mut f = Feasibility::default();
        let mut over = Vec2::zeros();
        let mut points = 0usize;
        self.sweep(demand, start, end, step, |_, r| {
            points += 1;
            let u = r.voltage.abs();
            f.peak_voltage = f.peak_voltage.sup(&u);
            f.peak_pressure = f.peak_pressure.sup(&r.load_pressure.abs());
            over += u.map(|x| f64::from(u8::from(x > limit)));
        });
        f.over_limit_pct = over * (100.0 / points.max(1) as f64);
        f
    }

    /// The least max|e| that the valve's voltage limit permits over [`start`, `end`] (grid
    /// `step`, s), by the plant's physics alone, for any controller without preview of the
    /// demand that is on the demand at some instant of the last `head_start` (s) before each
    /// stretch of infeasibility.
    ///
    /// For each actuator i and each stretch (grid points where the required voltage |u_req,i|
    /// exceeds the plant's `voltage_limit`, the first at t_s), the *true* plant ([`Plant`], the
    /// same equations) is started exactly on the demand's state at t_a = t_s − `head_start` (not
    /// before the previous stretch's episode ended): positions and velocities of the demand, the
    /// inverse's load pressures and spool positions, both actuators. It is driven with
    ///
    /// * actuator i on the rail in the direction the stretch needs (u_i = sgn(u_req,i(t_s))·u_max:
    ///   the widest spool opening the first-order valve reaches at every instant, and so the
    ///   largest flow the orifice passes against the load pressure at every instant);
    /// * the other actuator with its own required voltage, clipped at the limit (held over each
    ///   grid step as the mean of its two ends): it keeps following its part of the demand, so
    ///   the arm couples into actuator i as it would under a controller that tracks it.
    ///
    /// Its lag sgn·(y_d,i − y_i) grows while the rail cannot keep pace, also past the formal end
    /// of the stretch (the spool the demand needs can stay beyond the rail's after it), until
    /// the full-effort plant is back on the demand (lag ≤ 0 past t_s at a point where the demand
    /// is feasible again; a controller can at best be exactly on the demand there, and the next
    /// stretch starts from that best case) or the window ends. The largest positive lag over all
    /// stretches is [`CapacityBound::max_error`]; being ahead before t_s is not counted (a
    /// controller need not have pushed early).
    ///
    /// What it bounds: the positions a plant started on the demand at t_a can reach at a later
    /// instant lie between those of the two rails, so as long as more flow means more progress
    /// at every later instant (exactly so for the linearised actuator, whose position response
    /// to the voltage is non-negative; for this nonlinear coupled plant an assumption, checked
    /// against the closed loop in `tests/lab/tests/robustness.rs` and by `eha-robustness --sensing exact`)
    /// a controller on the demand at t_a is at least the lag behind, and one on the demand at a
    /// later instant (less head start) further. Not covered: a controller with preview, which
    /// can push earlier than `head_start`; one already behind does worse. Err if the plant
    /// cannot be built or the full-effort plant leaves its range.
    pub fn capacity_bound(
        &self,
        demand: impl Fn(f64) -> Demand,
        start: f64,
        end: f64,
        step: f64,
        head_start: f64,
    ) -> Result<CapacityBound, String> {
        let limit = self.cfg.voltage_limit;
        let mut req: Vec<(f64, RequiredInputs)> = Vec::new();
        self.sweep(&demand, start, end, step, |t, r| req.push((t, *r)));
        let mut plant = Plant::new(self.cfg)?;
        let mut bound = CapacityBound::default();
        for i in 0..2 {
            let mut k = 0;
            // The first grid point after the previous episode.
            let mut free = 0;
            while k < req.len() {
                if req[k].1.voltage[i].abs() <= limit {
                    k += 1;
                    continue;
                }
                bound.stretches[i] += 1;
                let direction = req[k].1.voltage[i].signum();
                // The episode starts `head_start` before the stretch (not before the previous
                // episode's end).
                let a = k
                    .saturating_sub((head_start / step).round() as usize)
                    .max(free);
                let (t0, r0) = req[a];
                Self::put_on_demand(&mut plant, t0, &demand(t0), &r0)?;
                let mut j = a;
                while j + 1 < req.len() {
                    let clipped = |r: &RequiredInputs| r.voltage.map(|u| u.clamp(-limit, limit));
                    let mut u = (clipped(&req[j].1) + clipped(&req[j + 1].1)) * 0.5;
                    u[i] = direction * limit;
                    plant
                        .step(u, &demand(req[j].0), step)
                        .map_err(|e| format!("full-effort plant from t = {t0} s: {e}"))?;
                    j += 1;
                    let (t, r) = req[j];
                    let lag = direction
                        * (demand(t).position[i] - plant.outputs().measurement.position[i]);
                    bound.max_error[i] = bound.max_error[i].max(lag);
                    if lag <= 0.0 && j > k && r.voltage[i].abs() <= limit {
                        break;
                    }
                }
                bound.longest_behind[i] = bound.longest_behind[i].max(req[j].0 - t0);
                free = j + 1;
                k = free;
            }
        }
        Ok(bound)
    }

    /// Puts `plant` exactly on the demand's state at `t`: positions and velocities of `d`, the
    /// load pressures and spool positions the inverse requires there (`r`).
    fn put_on_demand(
        plant: &mut Plant,
        t: f64,
        d: &Demand,
        r: &RequiredInputs,
    ) -> Result<(), String> {
        // Visit order (Plant's VisitState): time, y1, y2, v1, v2, pL1, pL2, xv1, xv2, held u,
        // held paper load.
        let mut x = save_state(plant);
        x[0] = t;
        for i in 0..2 {
            x[1 + i] = d.position[i];
            x[3 + i] = d.velocity[i];
            x[5 + i] = r.load_pressure[i];
            x[7 + i] = r.spool_position[i];
        }
        restore_state(plant, &x)?;
        plant.check_state()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::table1::STROKE;
    use crate::plant::Plant;
    use crate::types::DemandCase;

    /// The open-loop plant driven by the required voltage follows the demand: started on the
    /// demand's own state at t0 (position, velocity, the required pressure and spool), 0.2 s of
    /// the required voltage (held over each 0.1 ms step) keep it within 5 µm of y_d (measured:
    /// 1.4 nm on the coupled model, 2.4 µm on the paper model, which holds its demand-computed
    /// load over each step), where the voltage 2 % off drifts away by over 100 times more
    /// (0.43 / 0.50 mm).
    #[test]
    fn the_required_voltage_drives_the_plant_along_the_demand() {
        let demand = |t: f64| DemandCase::Case2.demand(t, STROKE);
        let t0 = 1.0;
        let step = 1e-4;
        for load_model in [LoadModel::Coupled, LoadModel::Paper] {
            let cfg = PlantConfig {
                load_model,
                ..PlantConfig::default()
            };
            let inv = InversePlant::new(&cfg).unwrap();
            let mut req = Vec::new();
            inv.sweep(demand, t0, t0 + 0.2, step, |t, r| req.push((t, *r)));
            let drift = |scale: f64| {
                let mut plant = Plant::new(cfg).unwrap();
                InversePlant::put_on_demand(&mut plant, t0, &demand(t0), &req[0].1).unwrap();
                let mut worst: f64 = 0.0;
                for w in req.windows(2) {
                    // the held voltage over [t_k, t_k+1]: the mean of the two ends (ZOH of a
                    // smooth signal sampled mid-interval)
                    let u = (w[0].1.voltage + w[1].1.voltage) * 0.5 * scale;
                    plant.step(u, &demand(w[0].0), step).unwrap();
                    let e = plant.outputs().measurement.position - demand(w[1].0).position;
                    worst = worst.max(e.amax());
                }
                worst
            };
            let exact = drift(1.0);
            let off = drift(1.02);
            eprintln!(
                "{load_model:?}: drift {exact:e} m exact, {off:e} m with the voltage 2 % off"
            );
            assert!(exact < 5e-6, "{load_model:?}: drift {exact} m");
            assert!(off > 100.0 * exact, "{load_model:?}: {off} vs {exact}");
        }
    }

    /// The grid is fine enough: halving the step changes the peak required voltage by < 1e-4.
    #[test]
    fn feasibility_converges_in_the_step() {
        let inv = InversePlant::new(&PlantConfig::default()).unwrap();
        let demand = |t: f64| DemandCase::Case2.demand(t, STROKE);
        let a = inv.feasibility(demand, 1.0, 3.0, 1e-4);
        let b = inv.feasibility(demand, 1.0, 3.0, 5e-5);
        assert!((a.peak() - b.peak()).abs() < 1e-4 * b.peak(), "{a:?} {b:?}");
        assert!(a.peak().is_finite() && a.peak() > 1.0);
    }
}
