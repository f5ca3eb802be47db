//! The servo path allocates nothing: the tick (with the 200 Hz kinematics), the mapping of
//! a glove record and the cable, counted by a global allocator wrapper.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::Point2;
use waldo_teleop::mapping::Mapping;
use waldo_teleop::servo::{refresh_kinematics, servo_tick, ServoData, Setup};
use waldo_teleop::ObjectSpec;

struct Counting;

// Counted per thread: the test harness's own threads allocate as they please.
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_servo_tick_allocates_nothing() {
    for object in [ObjectSpec::rigid_block(75.0), ObjectSpec::soft_block(75.0, 150.0)] {
        let setup = Setup::dexter(Some(object), 525.0, true);
        let open = [Point2::new(-50.0, 150.0), Point2::new(50.0, 150.0)];
        let squeeze = [Point2::new(-40.0, 150.0), Point2::new(40.0, 150.0)];
        let mut d = ServoData::new(&setup, &open, Point2::new(0.0, 150.0), 1).unwrap();
        let mapping = Mapping::new(waldo_hand::HandModel::new(waldo_hand::HandProfile::default()), 10.0, 0.0, 150.0);
        let mut hand = waldo_hand::HandData::new();
        let record = waldo_hand::GloveRecord::default();
        let before = allocs();
        for k in 0..2000u64 {
            if k % 10 == 0 {
                let b = allocs();
                std::hint::black_box(mapping.map(&mut hand, &record));
                assert_eq!(allocs() - b, 0, "map at {k}");
            }
            if k % 5 == 0 {
                let b = allocs();
                refresh_kinematics(&setup, &mut d);
                assert_eq!(allocs() - b, 0, "kin at {k}");
            }
            if k == 1500 {
                d.start_hold();
            }
            let cmd = if k < 300 { &open } else { &squeeze };
            std::hint::black_box(servo_tick(&setup, &mut d, cmd, k as f64 * 1e-3, 0.0));
        }
        assert_eq!(allocs() - before, 0);
    }
    // The Ch. 3 robot's three joints a finger, with its null-space posture.
    let setup = Setup::new(waldo_teleop::robot::Robot::explorer(), Some(ObjectSpec::rigid_block(60.0)), 525.0, true);
    let open = [Point2::new(-45.0, 40.0), Point2::new(45.0, 40.0)];
    let squeeze = [Point2::new(-35.0, 40.0), Point2::new(35.0, 40.0)];
    let mut d = ServoData::new(&setup, &open, Point2::new(0.0, 40.0), 1).unwrap();
    let before = allocs();
    for k in 0..2000u64 {
        if k % 5 == 0 {
            refresh_kinematics(&setup, &mut d);
        }
        let cmd = if k < 300 { &open } else { &squeeze };
        std::hint::black_box(servo_tick(&setup, &mut d, cmd, k as f64 * 1e-3, 0.0));
    }
    assert_eq!(allocs() - before, 0, "the three-joint servo allocated");
}
