//! Benchmark 3: one plant communication step of 1e-4 s (two RK4 substeps of the default
//! 50 µs), both load models, natively (`Plant::step`) and through the plant FMU's C ABI as a
//! host calls it (fmi2SetReal of the 8 inputs, fmi2DoStep, fmi2GetReal of the 8 states).
//! The plant replays the voltages of a settled CDOB closed loop, so its state is realistic.

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use eha::control::ControllerKind;
use eha::fmu::EhaArmPlant;
use eha::plant::{LoadModel, Plant};
use std::hint::black_box;

const LOADS: [(LoadModel, &str); 2] =
    [(LoadModel::Coupled, "coupled"), (LoadModel::Paper, "paper")];

/// One plant step with the recorded voltage. Out of line so that a profiler reports its cost
/// and call count.
#[inline(never)]
fn plant_step(p: &mut Plant, s: &Sample) {
    p.step(black_box(s.voltage), &s.demand, DT)
        .expect("plant step");
}

fn native(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_step/native");
    for (load, name) in LOADS {
        let rec = record(ControllerKind::CdobBackstepping, load);
        let mut p = rec.plant.clone();
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                plant_step(&mut p, &rec.window()[k]);
                k += 1;
                if k == REPLAY {
                    k = 0;
                    p.clone_from(&rec.plant);
                }
            })
        });
        black_box(p.outputs());
    }
    g.finish();
}

fn fmu(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_step/fmu");
    let in_vr = vrs::<EhaArmPlant, 8>(PLANT_INPUTS);
    let out_vr = vrs::<EhaArmPlant, 8>(PLANT_OUTPUTS);
    let [load_model] = vrs::<EhaArmPlant, 1>(["load_model"]);
    for (load, name) in LOADS {
        let rec = record(ControllerKind::CdobBackstepping, load);
        let inputs = rec.samples.iter().map(plant_inputs).collect();
        let host = Host::<EhaArmPlant>::new(&[(load_model, load as i32)]);
        let mut r = Replay::new(host, in_vr, inputs, &out_vr);
        let mut out = [0.0; 8];
        g.bench_function(name, |b| {
            b.iter(|| {
                r.round_trip(&out_vr, &mut out);
                black_box(&out);
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = criterion();
    targets = native, fmu
}
criterion_main!(benches);
