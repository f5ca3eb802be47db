//! Criterion benchmarks of the hand model's per-record paths (targets in DESIGN.md:
//! FK of all five tips ≤ 1 µs, finger IK ≤ 1 µs).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Point3;
use waldo_hand::{
    finger_ik, finger_joint_jacobian, forward_kinematics, forward_kinematics_record, length_jacobian, thumb_ik,
    thumb_joint_jacobian, thumb_mctwist_of, tip_param_jacobian, Finger, GloveRecord, HandData, HandJoints, HandModel,
    HandProfile, ThumbIkOptions, SENSOR_COUNT,
};

fn record() -> GloveRecord {
    let mut r = GloveRecord::default();
    for k in 0..SENSOR_COUNT {
        r.0[k] = 0.1 + 0.03 * k as f64;
    }
    r
}

fn benches(c: &mut Criterion) {
    let model = HandModel::new(HandProfile::default());
    let mut data = HandData::new();
    let rec = record();

    c.bench_function("fk: sensors -> all five tips", |b| {
        b.iter(|| {
            forward_kinematics_record(&model, &mut data, black_box(&rec));
            black_box(data.tip(Finger::Thumb));
        })
    });

    c.bench_function("fk + joint, length and parameter Jacobians of all five tips", |b| {
        b.iter(|| {
            forward_kinematics_record(&model, &mut data, black_box(&rec));
            let t = thumb_joint_jacobian(&model, &data);
            black_box(t);
            for f in Finger::ALL {
                black_box(length_jacobian(&model, &data, f));
                black_box(tip_param_jacobian(&model, &data, &rec, f));
                if f != Finger::Thumb {
                    black_box(finger_joint_jacobian(&model, &data, f));
                }
            }
        })
    });

    let mut j = HandJoints::default();
    j.fingers[0].abd = 0.1;
    j.fingers[0].mpj = 0.5;
    j.fingers[0].pij = 0.6;
    j.fingers[0].dij = 0.4;
    forward_kinematics(&model, &mut data, &j);
    let target = data.tip(Finger::Index);
    c.bench_function("finger ik (index, Sec. 4.3)", |b| {
        b.iter(|| black_box(finger_ik(&model, Finger::Index, black_box(&target), 0.0).unwrap()))
    });

    forward_kinematics_record(&model, &mut data, &rec);
    let reference = data.joints.thumb;
    let mut j2 = data.joints;
    j2.thumb.mpj += 0.05;
    j2.thumb.ij += 0.05;
    let (tw, _, _) = thumb_mctwist_of(model.profile(), j2.thumb.tr, j2.thumb.abd).unwrap();
    j2.thumb.mctwist = tw;
    forward_kinematics(&model, &mut data, &j2);
    let thumb_target: Point3<f64> = data.tip(Finger::Thumb);
    let opts = ThumbIkOptions::default();
    c.bench_function("thumb ik (nearest a reference, 0.07 rad away)", |b| {
        b.iter(|| black_box(thumb_ik(&model, black_box(&thumb_target), &reference, &opts, &mut data).unwrap()))
    });
}

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
