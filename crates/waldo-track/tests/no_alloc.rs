//! The per-record hot path allocates nothing (DESIGN.md: preallocated state, fixed-size
//! arrays for five fingers): counted by a global allocator wrapper.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_tracking_step_allocates_nothing() {
    use waldo_track::synth::{make_demo, sphere_grasp, SynthOptions};
    use waldo_track::{step, TrackModel, TrackOptions, TrackState};
    for ring in [false, true] {
        let grasp = sphere_grasp(ring);
        let demo =
            make_demo(&grasp, &SynthOptions { seconds: 1.0, noise_deg: 0.5, ..SynthOptions::default() }).unwrap();
        let model = TrackModel::new(demo.scene.clone(), grasp.profile, TrackOptions::default());
        let mut state = TrackState::new(&model);
        step(&model, &mut state, &demo.records[0], 0.01).unwrap();
        let before = ALLOCS.load(Ordering::Relaxed);
        for r in &demo.records[1..] {
            step(&model, &mut state, r, 0.01).unwrap();
        }
        let after = ALLOCS.load(Ordering::Relaxed);
        assert_eq!(after - before, 0, "{} allocations in {} steps", after - before, demo.records.len() - 1);
        assert!(state.stats.rolls > 0);
    }
}
