//! CPU time per tracking step (the thread's on-CPU time from /proc/thread-self/schedstat,
//! which a loaded machine does not inflate the way wall time is inflated).
use waldo_track::synth::{make_demo, sphere_grasp, SynthOptions};
use waldo_track::{step, TrackModel, TrackOptions, TrackState};

fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

fn main() {
    for ring in [false, true] {
        for passes in [1usize, 2, 3] {
            let grasp = sphere_grasp(ring);
            let demo = make_demo(&grasp, &SynthOptions { seconds: 2.0, ..SynthOptions::default() }).unwrap();
            let model = TrackModel::new(
                demo.scene.clone(),
                grasp.profile,
                TrackOptions { roll_passes: passes, ..TrackOptions::default() },
            );
            let mut state = TrackState::new(&model);
            let mut n = 0u64;
            let t0 = cpu_ns();
            for lap in 0..10 {
                let it: Box<dyn Iterator<Item = &waldo_hand::GloveRecord>> =
                    if lap % 2 == 0 { Box::new(demo.records.iter()) } else { Box::new(demo.records.iter().rev()) };
                for r in it {
                    step(&model, &mut state, r, 0.01).unwrap();
                    n += 1;
                }
            }
            let us = (cpu_ns() - t0) as f64 / 1000.0 / n as f64;
            let s = state.stats;
            println!(
                "{} fingers, {passes} pass(es): {us:.1} µs CPU per step; per step {:.2} rolls, {:.2} roll iterations",
                if ring { 4 } else { 3 },
                s.rolls as f64 / s.steps as f64,
                s.roll_iterations as f64 / s.steps as f64
            );
        }
    }
}
