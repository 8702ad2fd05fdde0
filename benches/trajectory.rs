//! One trajectory of run 0464 (0.16 s at 2^-8 s: 41 steps, with DIST, the located crossing and
//! contact, the minimum clearance and the final sample), per integrator and aerodynamic mode,
//! single-threaded. The seed's algorithm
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

criterion_group!(benches, trajectory);
criterion_main!(benches);
