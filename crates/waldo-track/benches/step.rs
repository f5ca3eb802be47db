//! One full tracking step (Sec. 6.3.5: commanded hand, pose solve, contacts, sliding,
//! rolling with IK, publish) with 3 and 4 fingers on a 50 mm sphere in motion.
//! Target: ≤ 50 µs per step (DESIGN.md).

use criterion::{criterion_group, criterion_main, Criterion};
use waldo_track::synth::{make_demo, sphere_grasp, SynthOptions};
use waldo_track::{step, TrackModel, TrackOptions, TrackState};

fn bench(c: &mut Criterion) {
    for ring in [false, true] {
        let grasp = sphere_grasp(ring);
        let demo = make_demo(&grasp, &SynthOptions { seconds: 2.0, ..SynthOptions::default() }).unwrap();
        let model = TrackModel::new(demo.scene.clone(), grasp.profile, TrackOptions::default());
        let mut state = TrackState::new(&model);
        let n = demo.records.len();
        // Ping-pong through the records so that the motion stays continuous.
        let mut k = 0usize;
        let mut dir = 1isize;
        let name = if ring { "step, 4 fingers in contact" } else { "step, 3 fingers in contact" };
        c.bench_function(name, |b| {
            b.iter(|| {
                step(&model, &mut state, &demo.records[k], 0.01).unwrap();
                if (k == n - 1 && dir > 0) || (k == 0 && dir < 0) {
                    dir = -dir;
                }
                k = (k as isize + dir) as usize;
            })
        });
        let held = state.fingers.iter().filter(|f| f.contact).count();
        assert_eq!(held, if ring { 4 } else { 3 }, "{:?}", state.stats);
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
