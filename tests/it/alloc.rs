//! The cycle loop allocates nothing (STYLE: no allocation inside the step
//! loop), for every model behind the enums: a counting global allocator
//! for this test binary, counted per thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use pevsize::powertrain::control::Minimiser;
use pevsize::powertrain::{AnyPowertrain, Control, Powertrain};

use crate::common::{forces, pass, vehicle};
use crate::maps::{map_engine_phev, sample_motor, MAP_MOTOR};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged; the
// counter is a const-initialised thread-local without destructor.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread by `f`.
fn allocations(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

/// Runs every procedure cycle of `car` once (after a warm-up), counting.
fn pass_allocations(car: &pevsize::Vehicle) -> u64 {
    let forces = forces(car);
    let pt = car.powertrain.as_ref().unwrap();
    let (soc, control) = match pt {
        AnyPowertrain::Parallel(p) => (
            p.hybrid.cs_soc_target,
            Control::ChargeSustaining {
                factor: 2.5,
                minimiser: Minimiser::FewCandidates,
            },
        ),
        AnyPowertrain::Electric(e) => (e.window.max, Control::Default),
        _ => (0.0, Control::Default),
    };
    let pass = pass(car, soc, control);
    let run = || {
        for f in &forces {
            std::hint::black_box(pt.run_pass(f, &pass, |_| {}));
        }
    };
    run();
    allocations(run)
}

#[test]
fn cycle_passes_allocate_nothing_with_willans_or_map_models() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 64]))) > 0);
    for file in ["hrv.toml", "hrv_map.toml", "bev_6to1.toml", "phev.toml"] {
        let car = pevsize::Vehicle::from_file(&vehicle(file)).unwrap();
        assert_eq!(pass_allocations(&car), 0, "{file}");
    }
    // A hybrid with both machines as maps: the ECMS search without lines.
    let dir = tempfile::tempdir().unwrap();
    sample_motor(dir.path());
    let path = map_engine_phev(dir.path(), MAP_MOTOR);
    let car = pevsize::Vehicle::from_file(&path).unwrap();
    assert_eq!(pass_allocations(&car), 0, "map engine and map motor");
}
