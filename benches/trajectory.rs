//! One trajectory of run 0464 (0.16 s at 2^-8 s: 41 steps, with DIST, the located crossing and
//! contact, the minimum clearance and the final sample), per integrator and aerodynamic mode,
//! single-threaded; and the contact check's cost, one corner against the whole outline. The report's
//! algorithm
//! compiled from Fortran is timed the same way by `benches/fortran_baseline.sh`, which runs this
//! benchmark too and prints both side by side.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nosecap::model::{AeroMode, Case, Integrator};
use std::path::Path;

fn run0464() -> Case {
    let deck = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/dcap/run0464.dcap");
    nosecap::config::load_dcap(&deck).expect("config/dcap/run0464.dcap")
}

fn trajectory(c: &mut Criterion) {
    let mut group = c.benchmark_group("trajectory");
    group.throughput(Throughput::Elements(1));
    for integrator in [Integrator::Rk4, Integrator::Legacy] {
        for (mode, mode_name) in [
            (AeroMode::Proximity, "proximity"),
            (AeroMode::FreeFlight, "sled"),
        ] {
            let mut case = run0464();
            case.options.integrator = integrator;
            case.options.aero_mode = mode;
            let id = format!("{}/{mode_name}", integrator.name());
            group.bench_function(id, |b| {
                b.iter(|| black_box(black_box(&case).run().expect("run 0464 runs")))
            });
        }
    }
    group.finish();
}

/// The contact check's cost, side by side in one run: run 0464 (rk4, afterbody) as the bare
/// trajectory (`Case::trajectory`: the same steps, no DIST, no contact check), with the report's
/// one corner (`srb_nose_cap_dist.toml`) and with the whole outline (the cap's vertices against
/// the pack and the pack's 6 vertices against the cap), both checked continuously.
fn contact(c: &mut Criterion) {
    let mut group = c.benchmark_group("contact");
    group.throughput(Throughput::Elements(1));
    let dist = nosecap::config::load_vehicle(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("config/vehicles/srb_nose_cap_dist.toml"),
    )
    .expect("config/vehicles/srb_nose_cap_dist.toml");
    let bare = run0464();
    group.bench_function("rk4/proximity/bare_trajectory", |b| {
        b.iter(|| black_box(black_box(&bare).trajectory().expect("run 0464 runs")))
    });
    for (name, vehicle) in [("single_corner", Some(dist)), ("whole_outline", None)] {
        let mut case = run0464();
        if let Some(v) = vehicle {
            case.vehicle = v;
        }
        group.bench_function(format!("rk4/proximity/{name}"), |b| {
            b.iter(|| black_box(black_box(&case).run().expect("run 0464 runs")))
        });
    }
    group.finish();
}

criterion_group!(benches, trajectory, contact);
criterion_main!(benches);
