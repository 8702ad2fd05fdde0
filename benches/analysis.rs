//! Throughput of the analysis layer on the report's run 0464 (issues 5, 11 and 14):
//!
//! - `analysis/trajectory/*`: one plain `Case::run` (the unit every sweep and dispersion run
//!   costs), single-threaded: trajectories per second per core.
//! - `analysis/dispersion_20000/threads=N`: a whole 20,000-run campaign on the sled (100 runs
//!   when `cargo test` runs it once as a check) with the built-in spec (the draws from the
//!   counter-based generator, the dispersed vehicle sharing the base's tables and moving its
//!   cap outline with the CG, the applied values read back, the run, the tally) on 1 thread and
//!   on every core: per run against `trajectory/run0464_sled`, and the scaling.
//! - `analysis/dispersion_nominal_20000/threads=1`: the same campaign with every spread 0 (each
//!   run the nominal case through the whole campaign): what the campaign adds, apart from what
//!   varied inputs change in the trajectory, against `trajectory/run0464_sled`.
//! - `analysis/dispersion_draw_and_build`: what a campaign adds to each trajectory (the draws,
//!   the dispersed case written into the thread's runner, the applied values read back).
//! - `analysis/reliability_grid/threads=N`: the grid phase of `nosecap reliability` on the sled
//!   (0.999 at 90 %: 2,302 runs at each of DV 22.16, 23.16 and 24.16 m/s, around the case's
//!   23.16 m/s where the dispersion runs), on every core: per run against
//!   `dispersion_20000/threads=N`.
//! - `analysis/min_delta_v/*`: one checked bisection (scan + bisection, about 37 runs).
//!
//! Run: `cargo bench --bench analysis`; the numbers quoted in the README came from it
//! (`benches/fortran_baseline.sh` runs the dispersion and trajectory lines beside the Fortran).

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nosecap::analysis::dispersion::{Campaign, Distribution, Spec};
use nosecap::analysis::reliability::{self, Definition, Requirement, Study};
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
    let runs: u64 = if measuring { 20_000 } else { 100 };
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
    // The same campaign with every spread 0: each run is the nominal case itself, through the
    // whole campaign (draws, case, read-back, record, tally), so that what the campaign adds is
    // timed apart from what varying inputs change in the trajectory (its branches, its
    // searches), against `trajectory/run0464_sled`.
    let mut nominal_spec = Spec::builtin();
    for (_, d) in &mut nominal_spec.parameters {
        match d {
            Distribution::Normal { sigma, .. } => *sigma = 0.0,
            Distribution::Uniform { half_width, .. } => *half_width = 0.0,
        }
    }
    let nominal = Campaign::new(
        &builtin_case("run0464_sled").expect("built-in case"),
        nominal_spec,
        1,
        runs,
    )
    .expect("campaign");
    let p = pool(1);
    g.throughput(Throughput::Elements(runs));
    g.bench_function(format!("dispersion_nominal_{runs}/threads=1"), |b| {
        b.iter(|| {
            let recs = p.install(|| nominal.run_range(0..runs, &|| {}).expect("runs"));
            black_box(nominal.tally(&recs, None))
        })
    });
    // The per-run cost a campaign adds to the trajectory: the draws, the dispersed case, the
    // applied values read back and checked.
    g.throughput(Throughput::Elements(1));
    g.sample_size(50);
    g.measurement_time(Duration::from_secs(4));
    let mut run = 0u64;
    let mut runner = campaign.runner();
    g.bench_function("dispersion_draw_and_build", |b| {
        b.iter(|| {
            run = (run + 1) % runs;
            black_box(runner.case(run).expect("builds").conditions)
        })
    });
    // The grid phase of a reliability campaign, on every core.
    let req =
        Requirement::new(0.999, 0.9, reliability::Criterion::ZeroFailure).expect("requirement");
    let def = Definition::new(Spec::builtin(), 1, None, req, (22.16, 24.16), 3, 0.05)
        .expect("definition");
    let study = Study::new(&builtin_case("run0464_sled").expect("case"), &[], def).expect("study");
    let p = pool(cores);
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(8));
    g.throughput(Throughput::Elements(study.grid_runs(study.def.runs)));
    g.bench_function(format!("reliability_grid/threads={cores}"), |b| {
        b.iter(|| p.install(|| black_box(study.grid(None, &|| {}, &|_, _| {}).expect("runs"))))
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
