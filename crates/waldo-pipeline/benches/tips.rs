//! The fingertips of 10,000 records through [`finite_tips`], as `waldo tips` and the
//! Python module's `tips` run them (a fresh output buffer per call, as the module
//! allocates its array): the Rust side of python/bench.py's batch figure.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use waldo_hand::{GloveRecord, HandData, HandModel, HandProfile, SENSOR_COUNT};
use waldo_pipeline::finite_tips;

fn bench(c: &mut Criterion) {
    // Raw sensor values spread over a glove's range, as python/bench.py draws them.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let records: Vec<GloveRecord> = (0..10_000)
        .map(|_| {
            let mut r = [0.0; SENSOR_COUNT];
            for v in &mut r {
                *v = rng.gen_range(0.0..1.2);
            }
            GloveRecord(r)
        })
        .collect();
    let model = HandModel::new(HandProfile::default());
    let mut data = HandData::new();
    c.bench_function("tips of 10,000 records", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(records.len() * 15);
            for r in &records {
                for p in finite_tips(&model, &mut data, black_box(r)).expect("finite") {
                    out.extend_from_slice(&[p.x, p.y, p.z]);
                }
            }
            out
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
