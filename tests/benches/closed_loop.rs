//! Benchmark 4: a native closed loop of 10 s (no FMI) for each controller, through the
//! closed-loop runner `eha_lab::sim::run`: 100 000 samples at 10 kHz, each measuring the plant,
//! stepping the controller and holding its voltage over a plant step of 1e-4 s (the plant's
//! default 50 µs RK4 substeps), coupled load model, demand case 1, the metrics accumulated as
//! the `closed-loop` binary does. One iteration is the whole run, building the plant and the
//! controller included.

// The benchmarks' shared settings (period, controller list, criterion settings), so that every
// figure is measured alike.
mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use eha::control::{ControllerConfig, Preset};
use eha::plant::LoadModel;
use eha::types::DemandCase;
use eha_lab::sim::{run, ClosedLoopConfig};
use std::hint::black_box;

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop_10s");
    g.sampling_mode(SamplingMode::Flat).sample_size(10);
    for (kind, name) in KINDS {
        let cfg = ClosedLoopConfig::new(
            DemandCase::Case1,
            LoadModel::Coupled,
            ControllerConfig::new(kind, Preset::CoupledArm),
        );
        assert_eq!((cfg.duration, cfg.control_rate), (10.0, 1.0 / DT));
        g.bench_function(name, |b| {
            b.iter(|| {
                let r = run(black_box(&cfg)).expect("closed-loop run");
                // The run must have tracked, or the figure would time a different trajectory.
                let worst = r.metrics[0].max_error_mm.max(r.metrics[1].max_error_mm);
                assert!(worst < 10.0, "{name}: tracking error reached {worst} mm");
                r
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = criterion();
    targets = closed_loop
}
criterion_main!(benches);
