//! Once its buffers have grown to a problem's size, a `GraspData` computes without
//! allocating: every allocation of this test binary is counted (this file holds one test,
//! so no other test allocates meanwhile).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use waldo_grasp::{epsilon_l1, quality, Contact, Grasp, GraspData};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_warm_grasp_data_allocates_nothing() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let grasps: Vec<Grasp> = (0..60)
        .map(|_| {
            let contacts = (0..4)
                .map(|_| {
                    let v = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0))
                        .normalize();
                    Contact { point: v * rng.gen_range(15.0..40.0), normal: -v }
                })
                .collect();
            Grasp::new(contacts, rng.gen_range(0.2..1.0))
        })
        .collect();
    let mut data = GraspData::new();
    let mut closed = 0;
    for g in &grasps {
        closed += quality(g, &mut data).unwrap().force_closure as usize;
        epsilon_l1(g, &mut data).unwrap();
    }
    assert!(closed >= 10 && closed < grasps.len(), "{closed} of {} closed", grasps.len());
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut sum = 0.0;
    for g in &grasps {
        let q = quality(g, &mut data).unwrap();
        sum += q.epsilon_l1 + q.epsilon_linf + epsilon_l1(g, &mut data).unwrap().1;
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(after - before, 0, "allocations while warm (qualities summing to {sum})");
}
