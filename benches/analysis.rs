//! Throughput of the analysis layer on the seed's run 0464 (issue 5):
//!
//! - `analysis/trajectory/*`: one plain `Case::run` (the unit every sweep and dispersion run
//!   costs), single-threaded: trajectories per second per core.
//! - `analysis/dispersion_10000/threads=N`: a whole 10,000-run campaign (100 runs when
//!   `cargo test` runs it once as a check) with the built-in spec
//!   (draws from 10 seeded streams, the vehicle rebuilt and validated, the applied values read
//!   back, the run, the tally) on 1 thread and on every core: the scaling.
//! - `analysis/dispersion_draw_and_build`: what a campaign adds to each trajectory (the draws,
//!   the vehicle rebuilt and validated, the applied values read back).
//! - `analysis/min_delta_v/*`: one checked bisection (scan + bisection, about 37 runs).
//!
//! Run: `cargo bench --bench analysis`; the numbers quoted in the README came from it.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nosecap::analysis::dispersion::{Campaign, Spec};
use nosecap::analysis::search::{self, SearchOptions};
use nosecap::config::builtin_case;
use std::time::Duration;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

fn analysis(c: &mut Criterion) {
    let mut g = c.benchmark_group("analysis");
    for name in ["run0464_proximity", "run0464_sled"] {
        let case = builtin_case(name).expect("built-in case");
        g.throughput(Throughput::Elements(1));
        g.bench_function(format!("trajectory/{name}"), |b| {
            b.iter(|| black_box(black_box(&case).run().expect("runs")))
        });
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // `cargo test` runs each benchmark once, unoptimised, to check it works: a short campaign.
    let measuring = std::env::args().any(|a| a == "--bench");
    let runs: u64 = if measuring { 10_000 } else { 100 };
    let campaign = Campaign::new(
        &builtin_case("run0464_sled").expect("built-in case"),
        Spec::builtin(),
        1,
        runs,
    )
    .expect("campaign");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(runs));
    let mut threads = vec![1];
    if cores > 1 {
        threads.push(cores);
    }
    for t in threads {
        let p = pool(t);
        g.bench_function(format!("dispersion_{runs}/threads={t}"), |b| {
            b.iter(|| {
                let recs = p.install(|| campaign.run_range(0..runs, &|| {}).expect("runs"));
                black_box(campaign.tally(&recs, None))
            })
        });
    }
    // The per-run cost a campaign adds to the trajectory: the draws (10 streams), the vehicle
    // rebuilt and validated, the applied values read back and checked.
    g.throughput(Throughput::Elements(1));
    g.sample_size(50);
    g.measurement_time(Duration::from_secs(4));
    let mut run = 0u64;
    g.bench_function("dispersion_draw_and_build", |b| {
        b.iter(|| {
            run = (run + 1) % runs;
            black_box(campaign.case_for(run).expect("builds"))
        })
    });
    g.sample_size(20);
    for name in ["run0464_proximity", "run0464_sled"] {
        let case = builtin_case(name).expect("built-in case");
        let opts = SearchOptions {
            delta_v_lo_mps: 5.0,
            delta_v_hi_mps: 60.0,
            ..SearchOptions::default()
        };
        let p = pool(1);
        g.bench_function(format!("min_delta_v/{name}/threads=1"), |b| {
            b.iter(|| p.install(|| black_box(search::min_delta_v(&case, &opts))))
        });
    }
    g.finish();
}

criterion_group!(benches, analysis);
criterion_main!(benches);
