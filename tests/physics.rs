//! Physics of the plant: equilibrium, leakage sag, energy, end stops, integrator convergence,
//! geometry, and the paper model's load levels.

use eha::arm_model::{Arm, ArmModel, MountGeometry};
use eha::params::{ArmParams, HydraulicParams};
use eha::plant::{LoadModel, Plant, PlantConfig, State};
use eha::types::{restore_state, save_state, Demand, DemandCase, Vec2};

const H: f64 = 1e-4; // 10 kHz communication step

/// Overwrites the plant's 8 dynamic states (visit order: time, states, held u, held load).
fn set_state(plant: &mut Plant, x: &State) {
    let mut saved = save_state(plant);
    saved[1..9].copy_from_slice(x.as_slice());
    restore_state(plant, &saved).expect("same plant, same state length");
}

fn plant_with(model: LoadModel, f: impl FnOnce(&mut PlantConfig)) -> Plant {
    let mut cfg = PlantConfig {
        load_model: model,
        ..PlantConfig::default()
    };
    f(&mut cfg);
    Plant::new(cfg).expect("valid plant")
}

fn rest_demand(y: Vec2) -> Demand {
    Demand {
        position: y,
        ..Demand::default()
    }
}

#[test]
fn static_equilibrium_under_gravity() {
    for model in [LoadModel::Coupled, LoadModel::Paper] {
        for y0 in [
            Vec2::zeros(),
            Vec2::new(0.02, -0.015),
            Vec2::new(-0.025, 0.027),
        ] {
            let mut p = plant_with(model, |c| c.start_position = y0);
            let u = p.holding_voltage();
            let o0 = p.outputs();
            for _ in 0..10_000 {
                p.step(u, &rest_demand(y0), H).unwrap();
            }
            let o = p.outputs();
            let dy = (o.measurement.position - y0).amax();
            let dv = o.measurement.velocity.amax();
            let dp = (o.measurement.load_pressure - o0.measurement.load_pressure).amax();
            assert!(
                dy < 1e-10 && dv < 1e-10 && dp < 1e-3,
                "{model:?} y0={y0}: dy={dy} dv={dv} dp={dp}"
            );
            assert!((p.time() - 1.0).abs() < 1e-9);
        }
    }
    // The holding pressure at mid-stroke by hand: the shoulder carries the whole arm's gravity
    // moment with the forearm hanging (its own gravity moment about the elbow is then zero).
    let a = ArmParams::default();
    let lf = ((a.forearm_with_load_inertia - a.forearm_inertia) / a.disc_mass).sqrt();
    let g1 = a.gravity
        * (a.upper_arm_mass * a.upper_arm_centroid * a.upper_arm_centroid_angle.cos()
            + (a.forearm_mass + a.disc_mass) * a.upper_arm_length);
    let _ = lf; // the forearm's first moment has no horizontal lever arm when hanging
    let g = MountGeometry::default();
    let r1 = g.moment_arms(g.joint_angles(Vec2::zeros()))[0];
    let ap = HydraulicParams::default().piston_area;
    let p = plant_with(LoadModel::Coupled, |_| ());
    let pl = p.outputs().measurement.load_pressure;
    assert!(
        (pl[0] - g1 / r1 / ap).abs() < 1.0,
        "pL1 {} vs hand {}",
        pl[0],
        g1 / r1 / ap
    );
    assert!(
        pl[1].abs() < 1.0,
        "hanging forearm needs no elbow pressure: {}",
        pl[1]
    );
    assert!(pl[0] > 6e5 && pl[0] < 8e5, "about 7 bar: {}", pl[0]);
}

#[test]
fn zero_input_leakage_sag() {
    for model in [LoadModel::Coupled, LoadModel::Paper] {
        let y0 = Vec2::new(0.0, 0.01);
        let mut p = plant_with(model, |c| c.start_position = y0);
        let p0 = p.outputs().measurement.load_pressure;
        // With the valve closed, the piston must displace what leaks: A_p·v = −C_tl·p_L.
        let h = HydraulicParams::default();
        let v_hand = -h.leakage_coefficient * p0 / h.piston_area;
        // Shoulder: 7.15 bar hold the arm at mid-stroke, plus 0.38 bar for the forearm's moment
        // with the elbow 10 mm out, so v ≈ −C_tl·(7.53 bar)/A_p ≈ −38 mm/s. Table 1's leakage is
        // about 1 l/min at 7.5 bar, a tenth of the rated valve flow.
        assert!(
            (v_hand[0] + 3.83e-2).abs() < 0.05e-2,
            "hand estimate {}",
            v_hand[0]
        );
        // The spool closes within a few T_sv; then watch 0.1 … 0.3 s.
        for _ in 0..1_000 {
            p.step(Vec2::zeros(), &rest_demand(y0), H).unwrap();
        }
        let y1 = p.outputs().measurement.position;
        let mut p_mean = Vec2::zeros();
        for _ in 0..2_000 {
            p.step(Vec2::zeros(), &rest_demand(y0), H).unwrap();
            p_mean += p.outputs().measurement.load_pressure / 2_000.0;
        }
        let o = p.outputs();
        let v_mean = (o.measurement.position - y1) / 0.2;
        let v_leak = -h.leakage_coefficient * p_mean / h.piston_area;
        for i in 0..2 {
            assert!(
                v_mean[i] < 0.0,
                "{model:?}: actuator {i} sags downwards, got {}",
                v_mean[i]
            );
            // Same order as the hand estimate on the start pressure (viscous damping and the
            // shrinking gravity moment lower the pressure as it sinks; the elbow's moment shrinks
            // fastest, since the sinking upper arm swings the forearm towards hanging) ...
            let ratio = v_mean[i] / v_hand[i];
            assert!(
                (if i == 0 { 0.5..1.05 } else { 0.2..1.05 }).contains(&ratio),
                "{model:?} {i}: sag {} vs hand {} m/s",
                v_mean[i],
                v_hand[i]
            );
            // ... and exactly the leakage of the pressure it actually carries.
            let ratio = v_mean[i] / v_leak[i];
            assert!(
                (0.97..1.03).contains(&ratio),
                "{model:?} {i}: sag {} vs leak {} m/s",
                v_mean[i],
                v_leak[i]
            );
        }
        assert!(o.measurement.spool_position.amax() < 1e-9, "valve closed");
    }
}

fn total_energy(p: &Plant, arm: &Arm) -> f64 {
    let cfg = p.config();
    let o = p.outputs();
    let y = o.measurement.position;
    let v = o.measurement.velocity;
    let th = cfg.geometry.joint_angles(y);
    let dth = cfg.geometry.joint_rates(y, v);
    let mut e = arm.kinetic_energy(th, dth) + arm.potential_energy(th);
    for i in 0..2 {
        let h = &cfg.hydraulics[i];
        let pl = o.measurement.load_pressure[i];
        // Fluid spring: with Q = C_tl = 0, ṗ = −(4β/V)·A_p·v, so V·p²/(8β) stores A_p·p·v.
        e += 0.5 * cfg.rod_mass[i] * v[i] * v[i] + h.half_volume * pl * pl / (8.0 * h.bulk_modulus);
    }
    e
}

#[test]
fn energy_balance_of_the_unforced_coupled_arm() {
    // No valve flow, no leakage, no viscous damping: arm + rods + fluid springs are conservative.
    let mut p = plant_with(LoadModel::Coupled, |c| {
        for h in &mut c.hydraulics {
            h.viscous_damping = 0.0;
            h.leakage_coefficient = 0.0;
            // A softer fluid spring lets the arm swing over millimetres, not micrometres.
            h.bulk_modulus = 1e7;
        }
        c.start_position = Vec2::new(0.005, -0.01);
    });
    let mut x = *p.state();
    x[2] = 0.06; // v1 (m/s)
    x[3] = -0.12; // v2
    x[6] = 0.0; // spools closed
    x[7] = 0.0;
    set_state(&mut p, &x);
    let arm = *p.arm_model().arm();
    let e0 = total_energy(&p, &arm);
    let ke0 = 0.5 * 300.0 * 0.06f64.powi(2);
    let (mut ymin, mut ymax) = (Vec2::repeat(1.0), Vec2::repeat(-1.0));
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        p.step(Vec2::zeros(), &Demand::default(), H).unwrap();
        worst = worst.max((total_energy(&p, &arm) - e0).abs());
        let y = p.outputs().measurement.position;
        ymin = ymin.inf(&y);
        ymax = ymax.sup(&y);
    }
    let swing = ymax - ymin;
    assert!(swing.min() > 1e-3, "the arm really moves: {swing}");
    assert!(p.outputs().stop_force.amax() == 0.0 && ymax.amax() < 0.032 && ymin.min() > -0.032);
    assert!(
        worst < 1e-7 * ke0.max(1.0),
        "energy drift {worst} J (KE scale {ke0} J)"
    );
}

#[test]
fn energy_balance_of_the_free_arm() {
    // The arm alone, as a double pendulum through large angles, with its own M, C, G.
    let arm = Arm::new(&ArmParams::default());
    let mut s = nalgebra::SVector::<f64, 4>::new(0.4, -1.0, 0.0, 1.5);
    let f = |s: &nalgebra::SVector<f64, 4>| {
        let th = Vec2::new(s[0], s[1]);
        let dth = Vec2::new(s[2], s[3]);
        let acc = arm.forward_dynamics(th, dth, Vec2::zeros());
        nalgebra::SVector::<f64, 4>::new(s[2], s[3], acc[0], acc[1])
    };
    let energy = |s: &nalgebra::SVector<f64, 4>| {
        let th = Vec2::new(s[0], s[1]);
        arm.kinetic_energy(th, Vec2::new(s[2], s[3])) + arm.potential_energy(th)
    };
    let e0 = energy(&s);
    let mut f = f;
    let mut worst: f64 = 0.0;
    let mut max_speed: f64 = 0.0;
    for _ in 0..30_000 {
        s = eha::plant::integrator::rk4_step(&mut f, &s, 1e-4);
        worst = worst.max((energy(&s) - e0).abs());
        max_speed = max_speed.max(s[2].abs());
    }
    assert!(max_speed > 3.0, "large swing: {max_speed} rad/s");
    assert!(worst < 1e-9, "energy drift {worst} J");
}

#[test]
fn end_stops_hold() {
    for model in [LoadModel::Coupled, LoadModel::Paper] {
        for sign in [1.0, -1.0] {
            let mut p = plant_with(model, |_| ());
            let lim = p.config().end_stops[0].limit;
            let u = Vec2::repeat(10.0 * sign);
            let mut worst: f64 = 0.0;
            for _ in 0..20_000 {
                p.step(u, &Demand::default(), H).unwrap();
                let y = p.outputs().measurement.position;
                worst = worst.max(y.amax() - lim);
            }
            let o = p.outputs();
            let settle = o.measurement.position.abs().add_scalar(-lim);
            assert!(worst < 1e-3, "{model:?} {sign}: penetration {worst} m");
            assert!(
                settle.min() > 0.0 && settle.max() < 5e-5,
                "{model:?} {sign}: resting at {settle}"
            );
            // The rods still bounce a little (the contact damping ramps in with penetration, and
            // off the stop only b and the fluid spring act), but only by micrometres.
            assert!(
                o.measurement.velocity.amax() < 1e-3,
                "{model:?} {sign}: {}",
                o.measurement.velocity
            );
            // Against the stop the valve's flow only makes up the leakage:
            // k_q·x_v,max·sqrt(p_s − p) = C_tl·p, solved here by bisection.
            let h = HydraulicParams::default();
            let q = h.flow_coefficient() * h.valve_gain * 10.0;
            let (mut lo, mut hi) = (0.0, h.supply_pressure);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if q * (h.supply_pressure - mid).sqrt() > h.leakage_coefficient * mid {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let pl = o.measurement.load_pressure * sign;
            assert!(
                pl.add_scalar(-lo).amax() < 0.01 * lo,
                "{model:?}: {pl} vs {lo} Pa"
            );
        }
    }
}

/// Runs 0.2 s of a rich, sign-definite excitation (no valve sign change, no stop contact: both
/// are non-smooth and would hide the method's order) with substep `dt`.
fn run_for_convergence(model: LoadModel, dt: f64) -> State {
    let mut p = plant_with(model, |c| {
        c.internal_step = dt;
        // No contact happens here; softer stops only let validation accept the coarsest step.
        for s in &mut c.end_stops {
            s.stiffness = 1e7;
            s.damping = 1e4;
        }
    });
    let case = DemandCase::Case1;
    for k in 0..2_000 {
        let t = k as f64 * H;
        let u = Vec2::new(
            3.0 + 2.0 * (2.0 * std::f64::consts::PI * 7.0 * t).sin(),
            2.0 + 1.5 * (40.0 * t).cos(),
        );
        p.step(u, &case.demand(t, eha::params::table1::STROKE), H)
            .unwrap();
    }
    *p.state()
}

#[test]
fn integrator_converges_at_fourth_order() {
    let scale = State::from_column_slice(&[1e-3, 1e-3, 1e-2, 1e-2, 1e5, 1e5, 1e-4, 1e-4]);
    for model in [LoadModel::Coupled, LoadModel::Paper] {
        let reference = run_for_convergence(model, 100e-6 / 16.0);
        let err = |dt: f64| {
            (run_for_convergence(model, dt) - reference)
                .component_div(&scale)
                .amax()
        };
        let (e100, e50, e25) = (err(100e-6), err(50e-6), err(25e-6));
        let (r1, r2) = (e100 / e50, e50 / e25);
        assert!(
            r1 > 10.0 && r2 > 10.0,
            "{model:?}: errors {e100:e} {e50:e} {e25:e}, ratios {r1} {r2}"
        );
        // The default 50 µs substep: scaled error (per mm, cm/s, bar, 0.1 mm) below 1e-7.
        assert!(e50 < 1e-7, "{model:?}: {e50:e}");
    }
}

#[test]
fn geometry_non_singular_between_stops() {
    let cfg = PlantConfig::default();
    let arm = ArmModel::new(&cfg.arm, &cfg.geometry);
    for i in 0..2 {
        let m = cfg.geometry.mounts[i];
        let lim = cfg.end_stops[i].limit;
        let mut prev = f64::NEG_INFINITY;
        for k in -1000..=1000 {
            let y = lim * k as f64 / 1000.0;
            let th = m.joint_angle(y);
            assert!(th > prev, "monotonic");
            prev = th;
            let r = m.moment_arm(th);
            assert!(
                r > 0.5 * m.rod_pin_radius,
                "actuator {i}: r = {r} at y = {y}"
            );
        }
    }
    // The reflected inertia stays finite and positive-definite over the whole box of positions.
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for a in -10..=10 {
        for b in -10..=10 {
            let y = Vec2::new(0.032 * a as f64 / 10.0, 0.032 * b as f64 / 10.0);
            let m = arm.reflected_inertia(&y);
            let det = m.determinant();
            assert!(m[(0, 0)] > 0.0 && det > 0.0);
            lo = lo.min(m[(1, 1)]);
            hi = hi.max(m[(0, 0)]);
        }
    }
    assert!(lo > 10.0 && hi < 2000.0, "reflected masses {lo} … {hi} kg");
}

#[test]
fn paper_model_loads_near_papers_levels_case1() {
    let mut p = plant_with(LoadModel::Paper, |_| ());
    let cfg = *p.config();
    let m = Vec2::new(cfg.arm.upper_arm_mass, cfg.arm.forearm_mass);
    let (mut dmax, mut pmax) = (Vec2::zeros(), 0.0f64);
    for k in 0..40_000 {
        let d = DemandCase::Case1.demand(k as f64 * H, eha::params::table1::STROKE);
        p.step(Vec2::zeros(), &d, H).unwrap();
        let o = p.outputs();
        dmax = dmax.sup(&o.disturbance.abs());
        // The pressure that tracks the demand: A_p·p_L = m·ÿ_d + b·ẏ_d + F_L (K = 0).
        for i in 0..2 {
            let h = &cfg.hydraulics[i];
            let f = m[i] * d.acceleration[i] + h.viscous_damping * d.velocity[i] + o.load_force[i];
            pmax = pmax.max((f / h.piston_area).abs());
        }
    }
    assert!(
        dmax[0] > 80.0 && dmax[0] < 250.0,
        "max|d1| = {} m/s²",
        dmax[0]
    );
    assert!(
        dmax[1] > 10.0 && dmax[1] < 250.0,
        "max|d2| = {} m/s²",
        dmax[1]
    );
    assert!(pmax < 14e5, "max|pL| needed = {} bar", pmax * 1e-5);
}

#[test]
fn non_finite_input_is_refused_and_leaves_the_plant_unchanged() {
    let mut p = plant_with(LoadModel::Paper, |_| ());
    p.step(Vec2::new(1.0, -1.0), &Demand::default(), H).unwrap();
    let before = p.clone().state().clone_owned();
    let t = p.time();
    assert!(p
        .step(Vec2::new(f64::NAN, 0.0), &Demand::default(), H)
        .is_err());
    assert!(p.step(Vec2::zeros(), &Demand::default(), f64::NAN).is_err());
    assert!(p.step(Vec2::zeros(), &Demand::default(), -1e-3).is_err());
    assert!(p.step(Vec2::zeros(), &Demand::default(), 1e12).is_err());
    let bad = Demand {
        velocity: Vec2::new(f64::INFINITY, 0.0),
        ..Demand::default()
    };
    assert!(p.step(Vec2::zeros(), &bad, H).is_err());
    assert_eq!(*p.state(), before);
    assert_eq!(p.time(), t);
    // The coupled model does not use the demand.
    let mut c = plant_with(LoadModel::Coupled, |_| ());
    assert!(c.step(Vec2::zeros(), &bad, H).is_ok());
}

#[test]
fn reset_and_state_round_trip() {
    let mut p = plant_with(LoadModel::Coupled, |_| ());
    let fresh = p.clone();
    for k in 0..500 {
        p.step(
            Vec2::new(2.0, -3.0),
            &DemandCase::Case2.demand(k as f64 * H, eha::params::table1::STROKE),
            H,
        )
        .unwrap();
    }
    let saved = save_state(&mut p);
    let mut q = fresh.clone();
    restore_state(&mut q, &saved).unwrap();
    for _ in 0..100 {
        p.step(Vec2::new(1.0, 1.0), &Demand::default(), H).unwrap();
        q.step(Vec2::new(1.0, 1.0), &Demand::default(), H).unwrap();
    }
    assert_eq!(p.state(), q.state());
    assert_eq!(p.outputs(), q.outputs());
    p.reset();
    assert_eq!(p.state(), fresh.state());
    assert_eq!(p.outputs(), fresh.outputs());
}
