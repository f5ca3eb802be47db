//! Grasp quality: four contacts, eight cone edges: one fixed precision grasp, and a
//! batch of varied random grasps (one grasp can be a lucky or an unlucky case).

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use waldo_grasp::{epsilon_l1, quality, Contact, Grasp, GraspData};

/// Four fingertips on a 30 mm sphere, as a precision grasp holds it.
fn four_finger_grasp() -> Grasp {
    let pts = [
        Vector3::new(30.0, 0.0, 0.0),
        Vector3::new(-15.0, 25.0, 5.0),
        Vector3::new(-15.0, -20.0, 15.0),
        Vector3::new(-5.0, 0.0, -29.0),
    ];
    let contacts = pts.iter().map(|p| Contact { point: *p, normal: -p.normalize() }).collect();
    Grasp::new(contacts, 0.5)
}

/// A random four-contact grasp: fingertips 15–40 mm from the centre of an object, the
/// normals tilted up to about 17° off the centre direction, μ in [0.2, 1].
fn random_grasp(rng: &mut ChaCha8Rng) -> Grasp {
    let contacts = (0..4)
        .map(|_| {
            let v =
                Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)).normalize();
            let tilt = Vector3::new(rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3));
            Contact { point: v * rng.gen_range(15.0..40.0), normal: (tilt - v).normalize() }
        })
        .collect();
    Grasp::new(contacts, rng.gen_range(0.2..1.0))
}

/// `n` random grasps, of which only those in force closure when `closed`.
fn batch(n: usize, closed: bool) -> Vec<Grasp> {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let mut data = GraspData::new();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let g = random_grasp(&mut rng);
        if !closed || epsilon_l1(&g, &mut data).unwrap().0 {
            out.push(g);
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let g = four_finger_grasp();
    let mut data = GraspData::new();
    c.bench_function("epsilon_l1, 4 contacts x 8 edges", |b| b.iter(|| epsilon_l1(black_box(&g), &mut data).unwrap()));
    c.bench_function("epsilon_l1 and epsilon_linf, 4 contacts x 8 edges", |b| {
        b.iter(|| quality(black_box(&g), &mut data).unwrap())
    });
    let closed = batch(100, true);
    let mixed = batch(100, false);
    let mut group = c.benchmark_group("batch of 100 random grasps, 4 contacts x 8 edges");
    group.throughput(Throughput::Elements(100));
    group.bench_function("epsilon_l1, all in force closure", |b| {
        b.iter(|| closed.iter().map(|g| epsilon_l1(black_box(g), &mut data).unwrap().1).sum::<f64>())
    });
    group.bench_function("epsilon_l1 and epsilon_linf, all in force closure", |b| {
        b.iter(|| closed.iter().map(|g| quality(black_box(g), &mut data).unwrap().epsilon_linf).sum::<f64>())
    });
    group.bench_function("epsilon_l1, closed or not as they fall", |b| {
        b.iter(|| mixed.iter().map(|g| epsilon_l1(black_box(g), &mut data).unwrap().1).sum::<f64>())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
