//! One step of the tracker: the integrated algorithm of Sec. 6.3.5 (Fig. 6-6) as named
//! stages over (`TrackModel`, `TrackState`), in the manner of MuJoCo's `mj_step`. The
//! inputs are checked at the boundary before any stage runs; each stage has its file:
//!
//! | stage | file | in ⇒ out | thesis |
//! |---|---|---|---|
//! | [`commanded_hand`] | [`commanded.rs`](crate::commanded) | glove record ⇒ filtered record, commanded joints, commanded tips | 6.2, 4.1 |
//! | initial contacts (the first record) | [`initial.rs`](crate::initial) | commanded tips, scene ⇒ contacts at rest at the scene's pose, offsets, virtual postures | 6.4.1, Eq. 6-1, 6-2 |
//! | [`begin_step`] | `step.rs` | state ⇒ the step's start pose, contacts, postures | 6.3.5 |
//! | [`solve_pose`] (A) | [`pose.rs`](crate::pose) | start pose, virtual tips on the object, commanded tips, contacts ⇒ pose, pushing, forces | 6.3.1, Eq. 6-1, 6-2 |
//! | [`update_contacts`] (B) | [`contacts.rs`](crate::contacts) | pose, commanded tips ⇒ contacts acquired / released | 6.3.2, Fig. 6-3 |
//! | [`slide`] (C) | [`slide.rs`](mod@crate::slide) | pose, forces, normals ⇒ at most one finger moved to its cone's edge (ψ = atan μ, pose solved again) or to ψ = 0 | 6.3.3, Eq. 6-3, 6-4 |
//! | D | `step.rs` | any grasp change in B or C ⇒ back to A (at most `max_grasp_loops` times) | 6.3.5 |
//! | [`roll`] (E) | [`roll.rs`](mod@crate::roll) | start contacts, new pose, finger IK ⇒ rolled contacts | 6.3.4, Eq. 6-5..6-14 |
//! | [`finish`] (F) | [`finish.rs`](mod@crate::finish) | contacts ⇒ virtual postures, virtual tips, forces; checked finite | 6.3.5 |
//!
//! [`step`] runs them ([`step_commanded`] from given commanded tips instead of the
//! commanded hand) on the immutable [`model`](crate::model) and the
//! [`state`](crate::state). The state is allocated once; a step allocates nothing.
//!
//! Choices beyond the thesis, each with the thesis's behaviour one option away:
//! - the commanded hand is filtered ([`TipFilter`](crate::TipFilter); `TipFilter::None`
//!   is the thesis);
//! - A and E are repeated `roll_passes` times (A E A E by default; 1 is the thesis):
//!   the thesis solves the pose with the contacts of the previous step and rolls after,
//!   so the pose lags the rolling by a step (a geometric factor r/(R + r) per step for a
//!   fingertip of radius r on a sphere of radius R); repeating the pair solves the step's
//!   pose and contacts together, and the first pass starts from the contacts moved on
//!   by the last step's rolling
//!   ([`TrackOptions::predict_rolling`](crate::TrackOptions::predict_rolling));
//! - a finger that slides stops on the edge of its friction cone, Coulomb's kinetic
//!   friction, instead of relaxing to ψ = 0 ([`SlideTo`](crate::SlideTo)), so the pull
//!   of a finger dragged over the object stays balanced by the others and the object
//!   stays still;
//! - the first record's unbalanced spring displacements are removed
//!   ([`TrackOptions::compensate_offsets`](crate::TrackOptions::compensate_offsets)).

use nalgebra::{Point3, Vector3};
use waldo_hand::{Finger, GloveRecord, SENSOR_NAMES};
use waldo_scene::Surface;

use crate::commanded::commanded_hand;
use crate::contacts::update_contacts;
use crate::error::TrackError;
use crate::finish::finish;
use crate::initial::initial_contacts;
use crate::model::TrackModel;
use crate::pose::solve_pose;
use crate::roll::{roll, roll_with, RollOptions};
use crate::slide::slide;
use crate::state::TrackState;

/// One glove record through the whole algorithm (Fig. 6-6). `dt` is the time since the
/// previous record (s). On error the state is left as before the step.
pub fn step(m: &TrackModel, d: &mut TrackState, record: &GloveRecord, dt: f64) -> Result<(), TrackError> {
    // Inputs are checked at the boundary (cf. MuJoCo's mj_checkPos): no NaN gets in.
    if let Some(k) = record.0.iter().position(|v| !v.is_finite()) {
        return Err(TrackError::NonFiniteRecord { sensor: SENSOR_NAMES[k], value: record.0[k] });
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(TrackError::BadTimeStep(dt));
    }
    let mut started = false;
    if !d.initialised {
        d.filter.reset();
        if let Some(start) = d.start_record {
            if let Some(k) = start.0.iter().position(|v| !v.is_finite()) {
                return Err(TrackError::NonFiniteRecord { sensor: SENSOR_NAMES[k], value: start.0[k] });
            }
            // The start's commanded hand places the grasp and is the filter's first
            // input; the record itself follows it through the filter.
            commanded_hand(m, d, &start, dt)?;
            initial_contacts(m, d);
            d.initialised = true;
            started = true;
        }
    }
    if let Err(e) = commanded_hand(m, d, record, dt) {
        if started {
            d.initialised = false; // the next step starts over
        }
        return Err(e);
    }
    run_stages(m, d)
}

/// The same step with the commanded fingertip points given directly (base frame)
/// instead of a glove record: for experiments and comparisons on the same inputs. The
/// commanded joints (the IK reference of the first step) stay as they were.
pub fn step_commanded(m: &TrackModel, d: &mut TrackState, commanded: &[Point3<f64>; 5]) -> Result<(), TrackError> {
    if let Some(f) = commanded.iter().position(|p| !p.coords.iter().all(|v| v.is_finite())) {
        return Err(TrackError::NonFiniteTip { finger: Finger::ALL[f].name() });
    }
    d.commanded = *commanded;
    d.measured = *commanded;
    run_stages(m, d)
}

/// Stages A..F after the commanded hand is known.
fn run_stages(m: &TrackModel, d: &mut TrackState) -> Result<(), TrackError> {
    if !d.initialised {
        initial_contacts(m, d);
        d.initialised = true;
    }
    // How far each rolling contact moved on the object in the last step.
    let mut rolled_by = [None; 5];
    if m.options.roll_passes > 1 && m.options.predict_rolling {
        for i in 0..5 {
            let (s0, st) = (&d.start_fingers[i], &d.fingers[i]);
            if st.rolled && s0.contact && st.contact {
                rolled_by[i] = Some(st.tip_obj - s0.tip_obj);
            }
        }
    }
    begin_step(d);
    predict_rolling(m, d, &rolled_by);
    let mut loops = 0;
    loop {
        solve_pose(m, d); // A
        let mut changed = update_contacts(m, d); // B
        changed |= slide(m, d); // C
        if !changed {
            break;
        }
        if loops >= m.options.max_grasp_loops {
            d.stats.grasp_loop_caps += 1;
            break;
        }
        loops += 1; // D: the grasp changed, solve the pose again
    }
    d.grasp_loops = loops;
    let passes = m.options.roll_passes.max(1);
    // The passes that a later one refines need not be tight.
    let rough = RollOptions { tolerance_mm: m.options.roll.tolerance_mm.max(1e-4), ..m.options.roll };
    for pass in 0..passes {
        d.stats.roll_passes += 1;
        if pass + 1 == passes {
            roll(m, d); // E
            break;
        }
        roll_with(m, d, &rough);
        // A again with the rolled contacts; stop once the pose no longer moves.
        let before = d.pose;
        solve_pose(m, d);
        let moved = (d.pose.translation.vector - before.translation.vector).norm();
        if moved < 1e-7 && d.pose.rotation.angle_to(&before.rotation) < 1e-9 {
            d.pose = before; // the pose the contacts were rolled for (within 0.1 nm)
            break;
        }
    }
    if let Err(e) = finish(m, d) {
        // Keep the state of before the step.
        d.pose = d.start_pose;
        d.fingers = d.start_fingers;
        d.virtual_joints = d.start_virtual_joints;
        return Err(e);
    }
    d.stats.steps += 1;
    Ok(())
}

/// Start of a step: (state) ⇒ (saved start pose, contacts, postures). Rolling works
/// from them, and every pass through A solves from the saved pose.
pub fn begin_step(d: &mut TrackState) {
    d.start_pose = d.pose;
    for f in d.fingers.iter_mut() {
        f.acquired = false;
        f.released = false;
        f.slid = false;
        f.rolled = false;
    }
    d.start_fingers = d.fingers;
    d.start_virtual_joints = d.virtual_joints;
}

/// The first pass's guess of the step's contacts (see [`TrackOptions::predict_rolling`]):
/// each contact that rolled in the last step moved on by as much again, on the offset
/// surface. Only Step A reads the guess; the rolling (E) starts from the step's start
/// contacts, so the passes converge to the same contacts and pose, from nearer.
fn predict_rolling(m: &TrackModel, d: &mut TrackState, rolled_by: &[Option<Vector3<f64>>; 5]) {
    let r = m.scene.fingertip_radius;
    for (st, by) in d.fingers.iter_mut().zip(rolled_by) {
        if let Some(by) = by {
            let sp = m.scene.object.closest(&(st.tip_obj + by));
            st.contact_obj = sp.point;
            st.normal_obj = sp.normal;
            st.tip_obj = sp.point + sp.normal * r;
        }
    }
}
