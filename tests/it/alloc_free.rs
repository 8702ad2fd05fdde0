//! Stepping a separation allocates nothing: a counting global allocator (this test binary's own)
//! counts the heap allocations made on the stepping thread between `case.start()` and the end of
//! the run, for both integrators and both aerodynamic modes, through the envelope crossing and
//! the contact of run 0464 (the events are built on the way, so their paths are covered too).

use nosecap::model::{AeroMode, Integrator};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the thread-locals may already be gone while a thread shuts down.
    let on = COUNTING.try_with(|c| c.get()).unwrap_or(false);
    if on {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations made on this thread by `f`.
fn allocations_in(f: impl FnOnce()) -> u64 {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|n| n.get())
}

#[test]
fn the_counter_sees_an_allocation() {
    // The instrument works: a Vec on this thread is counted.
    let n = allocations_in(|| {
        let v: Vec<u64> = std::hint::black_box(Vec::with_capacity(8));
        drop(v);
    });
    assert_eq!(n, 1);
}

#[test]
fn stepping_run0464_is_allocation_free() {
    let deck = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/dcap/run0464.dcap");
    let base = nosecap::config::load_dcap(&deck).expect("config/dcap/run0464.dcap");
    for integrator in [Integrator::Rk4, Integrator::Legacy] {
        for mode in [AeroMode::Proximity, AeroMode::FreeFlight] {
            let mut case = base.clone();
            case.options.integrator = integrator;
            case.options.aero_mode = mode;
            let mut sep = case.start().expect("start");
            let (mut steps, mut crossings, mut contacts) = (0, 0, 0);
            let n = allocations_in(|| {
                for out in sep.steps() {
                    let out = out.expect("step");
                    steps += 1;
                    crossings += usize::from(out.crossing.is_some());
                    contacts += usize::from(out.contact.is_some());
                }
                std::hint::black_box(sep.summary());
            });
            let what = format!("{} {mode:?}", integrator.name());
            assert_eq!(steps, 41, "{what}");
            assert_eq!(crossings, 1, "{what}: run 0464 crosses the envelope line");
            if mode == AeroMode::Proximity {
                assert_eq!(
                    contacts, 1,
                    "{what}: run 0464 with the afterbody hits the pack"
                );
            }
            assert_eq!(n, 0, "{what}: {n} heap allocations while stepping");
        }
    }
}
