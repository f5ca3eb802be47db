//! Synthetic demonstrations with ground truth, for the tracker's own tests and
//! benchmarks (feature `synth`; the full simulated glove wearer lives in `waldo-glove`).
//!
//! A known object trajectory is imposed; the true fingertips stay on the object at
//! exactly r from its surface and roll without slipping (the rolling search of
//! [`crate::roll`] at `substeps` sub-steps per record, with the true hand's IK for the
//! fingertip orientation); the commanded fingertips are the true ones pushed toward
//! their centroid by a grip squeeze — a squeeze whose spring forces and moments
//! balance (Σ s_f = 0 and Σ (p_f − p̄) × s_f = 0), so the true pose is the quasi-static
//! equilibrium; the commanded postures come from IK (the thumb's nearest its true
//! posture) and are turned into glove records by the profile's inverse sensor model,
//! optionally with Gaussian joint noise.

use nalgebra::{Isometry3, Matrix2, Matrix3, Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use waldo_hand::{
    forward_kinematics, sensors_from_joints, Finger, FingerJoints, GloveRecord, HandData, HandJoints, HandModel,
    HandProfile, ThumbIkOptions, ThumbJoints,
};
use waldo_scene::{Scene, Shape, Sphere, Surface};

use crate::hand::{place_tip, FingerSolver};
use crate::roll::{roll_contact, RollOptions, RollReference};

/// A grasp: the scene and, per digit, whether it holds the object and the direction
/// (object frame) from the object's centre to its contact.
#[derive(Debug, Clone)]
pub struct SynthGrasp {
    pub scene: Scene,
    pub profile: HandProfile,
    pub holding: [bool; 5],
    pub directions: [Vector3<f64>; 5],
    /// The posture of the digits that do not hold the object (well away from it).
    pub rest: HandJoints,
}

/// A 50 mm sphere held in the thumb, index and middle (Sec. 6.4.2), or also the ring
/// (`with_ring`), by the default hand: r = 8 mm, μ = 1.
pub fn sphere_grasp(with_ring: bool) -> SynthGrasp {
    let scene = Scene {
        object: Shape::Sphere(Sphere { radius: 25.0 }),
        pose: Isometry3::translation(85.0, 65.0, -20.0),
        fingertip_radius: 8.0,
        friction: 1.0,
        stiffness: 1.0,
        contacts: None,
    };
    let rest = HandJoints {
        thumb: ThumbJoints { tr: 1.35, abd: 0.15, mctwist: 0.52, mpj: 0.84, ij: 0.86 },
        fingers: [FingerJoints { abd: 0.0, mpj: 0.1, pij: 0.15, dij: 0.1 }; 4],
    };
    SynthGrasp {
        scene,
        profile: HandProfile::default(),
        holding: [true, true, true, with_ring, false],
        directions: [
            Vector3::new(-1.0, 0.0, 0.25).normalize(),
            Vector3::new(0.8, 0.0, 0.6).normalize(),
            Vector3::new(0.9, 0.0, -0.2).normalize(),
            Vector3::new(0.7, 0.0, -0.7).normalize(),
            Vector3::new(0.0, 1.0, 0.0),
        ],
        rest,
    }
}

/// A pencil (a cylinder of radius 4 mm, 140 mm long, its axis along the base y) held
/// between the thumb and the index pads, to be rolled between them.
pub fn pencil_grasp() -> SynthGrasp {
    let mut g = sphere_grasp(false);
    g.holding = [true, true, false, false, false];
    g.directions[0] = Vector3::new(-1.0, 0.0, 0.0);
    g.directions[1] = Vector3::new(1.0, 0.0, 0.0);
    g.scene.object = Shape::Cylinder(waldo_scene::Cylinder { radius: 4.0, half_length: 70.0 });
    let axis_up = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2);
    g.scene.pose = Isometry3::from_parts(Translation3::new(95.0, 55.0, 0.0), axis_up);
    g
}

/// How to make a demonstration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthOptions {
    pub seconds: f64,
    pub rate_hz: f64,
    /// Mean distance by which the commanded tips are pushed in (mm).
    pub squeeze_mm: f64,
    /// Rolling sub-steps per record for the truth.
    pub substeps: usize,
    /// Standard deviation of the joint noise (deg); 0 for none.
    pub noise_deg: f64,
    pub seed: u64,
    /// Motion amplitudes: x and z translation (mm), rotation about y (rad).
    pub amplitude_mm: [f64; 2],
    pub amplitude_rad: f64,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            seconds: 4.0,
            rate_hz: 100.0,
            squeeze_mm: 3.0,
            substeps: 10,
            noise_deg: 0.0,
            seed: 1,
            amplitude_mm: [6.0, 5.0],
            amplitude_rad: 0.25,
        }
    }
}

/// The imposed motion: the initial pose moved in the base frame's x and z and turned
/// about the base y axis through the object's centre (the planar motion of Sec. 6.4.2).
pub fn motion(opts: &SynthOptions, initial: &Isometry3<f64>, t: f64) -> Isometry3<f64> {
    let [ax, az] = opts.amplitude_mm;
    let dx = ax * (2.0 * std::f64::consts::PI * 0.35 * t).sin();
    let dz = az * (2.0 * std::f64::consts::PI * 0.23 * t).sin();
    let th = opts.amplitude_rad * (2.0 * std::f64::consts::PI * 0.3 * t).sin();
    let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), th);
    let c = initial.translation.vector + Vector3::new(dx, 0.0, dz);
    Isometry3::from_parts(Translation3::from(c), rot * initial.rotation)
}

/// A demonstration with its truth.
#[derive(Debug, Clone)]
pub struct SynthDemo {
    pub scene: Scene,
    pub records: Vec<GloveRecord>,
    pub times: Vec<f64>,
    /// The true object pose after each record.
    pub truth: Vec<Isometry3<f64>>,
    /// The true (virtual-hand) fingertip points, base frame.
    pub true_tips: Vec<[Point3<f64>; 5]>,
    /// The commanded fingertip points before noise, base frame.
    pub commanded_tips: Vec<[Point3<f64>; 5]>,
}

/// A deterministic Gaussian source (xorshift64* and Box–Muller).
pub struct Gauss {
    s: u64,
    spare: Option<f64>,
}

impl Gauss {
    pub fn new(seed: u64) -> Self {
        Gauss { s: seed.wrapping_mul(0x9E3779B97F4A7C15) | 1, spare: None }
    }
    fn uniform(&mut self) -> f64 {
        self.s ^= self.s >> 12;
        self.s ^= self.s << 25;
        self.s ^= self.s >> 27;
        let v = self.s.wrapping_mul(0x2545F4914F6CDD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// One standard normal sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

struct TrueFinger {
    reference: RollReference,
}

/// Make a demonstration of `grasp` following [`motion`]. Errors say which finger
/// could not follow (out of reach).
pub fn make_demo(grasp: &SynthGrasp, opts: &SynthOptions) -> Result<SynthDemo, String> {
    let model = HandModel::new(grasp.profile);
    let solver = FingerSolver::new(&model);
    let r = grasp.scene.fingertip_radius;
    let shape = grasp.scene.object;
    let thumb_opts = ThumbIkOptions { tolerance_mm: 1e-10, max_iterations: 400 };
    let roll_opts = RollOptions { tolerance_mm: 1e-11, ..RollOptions::default() };
    let mut scratch = HandData::new();
    let pose0 = grasp.scene.pose;
    let mut joints = grasp.rest;
    let mut fingers: [Option<TrueFinger>; 5] = [None, None, None, None, None];
    let rot_of = |p: &Isometry3<f64>| *p.rotation.to_rotation_matrix().matrix();
    for f in Finger::ALL {
        let i = f.index();
        if !grasp.holding[i] {
            continue;
        }
        let sp = shape.closest(&Point3::from(grasp.directions[i] * 100.0));
        let tip = sp.point + sp.normal * r;
        let (rot_w, posture) = place_tip(&model, &solver, f, &(pose0 * tip), &joints, &thumb_opts, &mut scratch)
            .ok_or_else(|| format!("the {f} cannot reach its initial contact"))?;
        posture.store(f, &mut joints);
        fingers[i] = Some(TrueFinger {
            reference: RollReference {
                tip,
                contact: sp.point,
                normal: sp.normal,
                tip_rot: rot_of(&pose0).transpose() * rot_w,
            },
        });
    }
    let n = (opts.seconds * opts.rate_hz).round() as usize;
    let dt = 1.0 / opts.rate_hz;
    let mut demo = SynthDemo {
        scene: grasp.scene.clone(),
        records: Vec::with_capacity(n),
        times: Vec::with_capacity(n),
        truth: Vec::with_capacity(n),
        true_tips: Vec::with_capacity(n),
        commanded_tips: Vec::with_capacity(n),
    };
    let mut noise = Gauss::new(opts.seed);
    let sigma = opts.noise_deg.to_radians();
    let mut prev_t = 0.0;
    for k in 0..n {
        let t = k as f64 * dt;
        // The truth: roll every holding finger along the sub-steps of the motion.
        let subs = if k == 0 { 1 } else { opts.substeps.max(1) };
        let mut pose = motion(opts, &pose0, prev_t);
        for s in 1..=subs {
            let ts = prev_t + (t - prev_t) * s as f64 / subs as f64;
            pose = motion(opts, &pose0, ts);
            let rot_t = rot_of(&pose);
            for f in Finger::ALL {
                let i = f.index();
                let Some(tf) = fingers[i].as_mut() else { continue };
                let refj = joints;
                let orient = |a: &Point3<f64>| -> Option<Matrix3<f64>> {
                    let (rw, _) = place_tip(&model, &solver, f, &(pose * a), &refj, &thumb_opts, &mut scratch)?;
                    Some(rot_t.transpose() * rw)
                };
                let out = roll_contact(
                    &shape,
                    r,
                    &tf.reference,
                    Vector2::zeros(),
                    &mut -Matrix2::identity(),
                    &roll_opts,
                    orient,
                )
                .ok_or_else(|| format!("the true {f} cannot follow the object at t = {ts:.3} s"))?;
                let (rw, posture) = place_tip(&model, &solver, f, &(pose * out.tip), &refj, &thumb_opts, &mut scratch)
                    .ok_or_else(|| format!("the true {f} cannot reach its contact at t = {ts:.3} s"))?;
                posture.store(f, &mut joints);
                tf.reference = RollReference {
                    tip: out.tip,
                    contact: out.contact,
                    normal: out.normal,
                    tip_rot: rot_t.transpose() * rw,
                };
            }
        }
        prev_t = t;
        // The commanded tips: the true tips squeezed toward their centroid.
        let mut tips = [Point3::origin(); 5];
        let mut centroid = Vector3::zeros();
        let mut count = 0.0;
        for f in Finger::ALL {
            let i = f.index();
            if let Some(tf) = &fingers[i] {
                tips[i] = pose * tf.reference.tip;
                centroid += tips[i].coords;
                count += 1.0;
            }
        }
        let mut commanded_joints = joints;
        let mut commanded = [Point3::origin(); 5];
        let mut rest_data = HandData::new();
        forward_kinematics(&model, &mut rest_data, &joints);
        if count > 0.0 {
            centroid /= count;
            let spread: f64 =
                (0..5).filter(|i| fingers[*i].is_some()).map(|i| (centroid - tips[i].coords).norm()).sum::<f64>()
                    / count;
            let lambda = if spread > 0.0 { opts.squeeze_mm / spread } else { 0.0 };
            for f in Finger::ALL {
                let i = f.index();
                if fingers[i].is_none() {
                    commanded[i] = rest_data.tip(f);
                    continue;
                }
                let c = tips[i] + (centroid - tips[i].coords) * lambda;
                commanded[i] = c;
                let (_, posture) = place_tip(&model, &solver, f, &c, &joints, &thumb_opts, &mut scratch)
                    .ok_or_else(|| format!("the commanded {f} is out of reach at t = {t:.3} s"))?;
                posture.store(f, &mut commanded_joints);
            }
        }
        if sigma > 0.0 {
            let t = &mut commanded_joints.thumb;
            t.tr += sigma * noise.sample();
            t.abd += sigma * noise.sample();
            t.mpj += sigma * noise.sample();
            t.ij += sigma * noise.sample();
            for fj in commanded_joints.fingers.iter_mut() {
                fj.abd += sigma * noise.sample();
                fj.mpj += sigma * noise.sample();
                fj.pij += sigma * noise.sample();
                fj.dij += sigma * noise.sample();
            }
        }
        let record = sensors_from_joints(&grasp.profile, &commanded_joints, [0.0; 3]).map_err(|e| e.to_string())?;
        demo.records.push(record);
        demo.times.push(t);
        demo.truth.push(pose);
        demo.true_tips.push(tips);
        demo.commanded_tips.push(commanded);
    }
    Ok(demo)
}

/// A model and a state holding the 50 mm sphere of [`sphere_grasp`] at rest after its
/// first record, the digits `fingers` taking part, unfiltered: the start of the
/// per-stage tests and of the comparisons with a dynamic object.
pub fn held_sphere(fingers: [bool; 5]) -> (crate::TrackModel, crate::TrackState) {
    use crate::{step, TipFilter, TrackModel, TrackOptions, TrackState};
    let grasp = sphere_grasp(false);
    let demo = make_demo(&grasp, &SynthOptions { seconds: 0.01, ..SynthOptions::default() })
        .expect("the sphere grasp is reachable");
    let opts = TrackOptions { filter: TipFilter::None, fingers, ..TrackOptions::default() };
    let model = TrackModel::new(demo.scene.clone(), grasp.profile, opts);
    let mut state = TrackState::new(&model);
    step(&model, &mut state, &demo.records[0], 0.01).expect("the first record is finite");
    (model, state)
}

/// A step response's summary: one coordinate sampled every glove record (10 ms) after
/// a step command, for the comparisons with a dynamic object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepResponse {
    /// The largest value.
    pub peak: f64,
    /// Half the peak-to-peak swing over the second half of the samples.
    pub ringing: f64,
    /// Time until it stays within 0.1 mm of its final value (ms).
    pub settle_ms: f64,
    /// The last value.
    pub final_x: f64,
}

impl StepResponse {
    /// The summary of `xs` (at least one sample).
    pub fn of(xs: &[f64]) -> Self {
        let final_x = *xs.last().expect("a response has samples");
        let late = &xs[xs.len() / 2..];
        let (lo, hi) = late.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
        let last_out = xs.iter().rposition(|x| (x - final_x).abs() >= 0.1).map_or(0, |k| k + 1);
        StepResponse {
            peak: xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            ringing: 0.5 * (hi - lo),
            settle_ms: 10.0 * (last_out + 1) as f64,
            final_x,
        }
    }
}

/// The thesis's watermelon seed (Sec. 6.3.1), set up: the [`held_sphere`] between thumb
/// and index alone, both commanded 20 mm inside it along their line ("each two cm
/// inside") for five records, so that the quasi-static object has settled; then the
/// thumb's command moved 2 mm sideways. Returns the model, the settled state, the
/// squeezed commands and the moved ones.
pub fn watermelon_seed() -> (crate::TrackModel, crate::TrackState, [Point3<f64>; 5], [Point3<f64>; 5]) {
    let (m, mut d) = held_sphere([true, true, false, false, false]);
    let (t, i) = (d.virtual_tips[0], d.virtual_tips[1]);
    let u = (i - t).normalize();
    let mut squeezed = d.commanded;
    squeezed[0] = t + u * 20.0;
    squeezed[1] = i - u * 20.0;
    for _ in 0..5 {
        crate::step_commanded(&m, &mut d, &squeezed).expect("finite commands");
    }
    let mut moved = squeezed;
    moved[0] += u.cross(&Vector3::y()).normalize() * 2.0;
    (m, d, squeezed, moved)
}
