//! Benchmarks 1 and 2, and the floors of the FMI layer:
//!
//! * `controller_step/native/<kind>` — one sample of each controller through
//!   [`AnyController`](eha::control::AnyController), no FMI, at 10 kHz;
//! * `controller_fmu/<kind>` — the controller FMU's host round trip through the C ABI:
//!   fmi2SetReal of the 14 inputs, fmi2DoStep(1e-4 s), fmi2GetReal of the 6 outputs;
//! * `fmi_floor/*` — the same round trip on a feedthrough model with the same 14 inputs and 6
//!   outputs (what the generic layer costs with nothing behind it), its three calls one by
//!   one, and an empty out-of-line `extern "C"` call.
//!
//! The controllers replay the measurements and demands of their own settled closed loop on the
//! coupled plant (case 1), so observers, filters and saturation are in a realistic state.

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use eha::control::{AnyController, ControlOutput, Controller};
use eha::fmi2::types::{fmi2Boolean, fmi2Component, fmi2OK, fmi2Real, fmi2Status, fmi2True};
use eha::fmu::EhaController;
use eha::plant::LoadModel;
use std::hint::black_box;

/// One controller sample. Out of line so that a profiler reports its cost and call count.
#[inline(never)]
fn sample(ctl: &mut AnyController, s: &Sample) -> ControlOutput {
    ctl.step(DT, black_box(&s.meas), black_box(&s.demand))
}

fn native(c: &mut Criterion) {
    let mut g = c.benchmark_group("controller_step/native");
    for (kind, name) in KINDS {
        let rec = record(kind, LoadModel::Coupled);
        let mut ctl = rec.controller.clone();
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                let out = sample(&mut ctl, &rec.window()[k]);
                k += 1;
                if k == REPLAY {
                    k = 0;
                    ctl.clone_from(&rec.controller);
                }
                out
            })
        });
    }
    g.finish();
}

fn fmu(c: &mut Criterion) {
    let mut g = c.benchmark_group("controller_fmu");
    let in_vr = vrs::<EhaController, 14>(CONTROLLER_INPUTS);
    let out_vr = vrs::<EhaController, 6>(CONTROLLER_OUTPUTS);
    let [controller, preset] = vrs::<EhaController, 2>(["controller", "preset"]);
    // The same gain set as the native benchmark (the coupled-arm preset, code 1), not the FMU's
    // default (bench, which adds the velocity estimator and two stage observers).
    let coupled_arm = 1;
    for (kind, name) in KINDS {
        let rec = record(kind, LoadModel::Coupled);
        let inputs = rec.samples.iter().map(controller_inputs).collect();
        let host = Host::<EhaController>::new(&[(controller, kind as i32), (preset, coupled_arm)]);
        let mut r = Replay::new(host, in_vr, inputs, &out_vr);
        let mut out = [0.0; 6];
        g.bench_function(name, |b| {
            b.iter(|| {
                r.round_trip(&out_vr, &mut out);
                black_box(&out);
            })
        });
    }
    g.finish();
}

fn floor(c: &mut Criterion) {
    let mut g = c.benchmark_group("fmi_floor");
    let (in_vr, out_vr) = feedthrough_vrs();
    let inputs: [f64; FT_INPUTS] = std::array::from_fn(|i| 0.1 * i as f64);
    let mut out = [0.0; FT_OUTPUTS];
    // The same replay (and rewind every REPLAY round trips) as the controller FMU.
    let series = (0..SETTLE + REPLAY)
        .map(|k| std::array::from_fn(|i| inputs[i] + 1e-6 * k as f64))
        .collect();
    let mut r = Replay::new(Host::<Feedthrough>::new(&[]), in_vr, series, &out_vr);
    g.bench_function("feedthrough_round_trip", |b| {
        b.iter(|| {
            r.round_trip(&out_vr, &mut out);
            black_box(&out);
        })
    });
    let mut h = Host::<Feedthrough>::new(&[]);
    g.bench_function("feedthrough_set_real_14", |b| {
        b.iter(|| h.set_reals(&in_vr, black_box(&inputs)))
    });
    g.bench_function("feedthrough_do_step", |b| b.iter(|| h.do_step(DT)));
    g.bench_function("feedthrough_get_real_6", |b| {
        b.iter(|| {
            let s = h.get_reals(&out_vr, &mut out);
            black_box(&out);
            s
        })
    });
    h.round_trip(&in_vr, &inputs, &out_vr, &mut out);
    assert_eq!(
        out[..],
        inputs[..FT_OUTPUTS],
        "the feedthrough copies its inputs"
    );
    // Through a function pointer, as a host calls a symbol it looked up.
    let f: extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status =
        black_box(empty_do_step);
    g.bench_function("empty_extern_call", |b| {
        b.iter(|| {
            let s = f(black_box(std::ptr::null_mut()), 0.0, DT, fmi2True);
            debug_assert_eq!(s, fmi2OK);
            s
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = criterion();
    targets = native, fmu, floor
}
criterion_main!(benches);
