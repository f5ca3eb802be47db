//! The initial contacts, on the first record only (Sec. 6.4.1: the model's fingers "in
//! the same grasp configuration as the user's hand"): commanded tips, scene ⇒ the object
//! at the scene's pose, the fingers in contact moved along the surface until that pose
//! is their equilibrium (zero net force and moment, Eq. 6-1, 6-2), the offsets of
//! `compensate_offsets` (the first record's unbalanced spring displacements; a listed
//! finger whose commanded tip misses the surface taken to press like the others), and
//! the virtual postures (Step F's placement).

use nalgebra::{Point3, Vector3, SVD};
use waldo_hand::Finger;
use waldo_scene::{Surface, SurfacePoint};

use crate::contacts::touch_at;
use crate::finish::place_virtual_fingers;
use crate::model::TrackModel;
use crate::state::{FingerState, TrackState};

/// How far a finger the scene lists in contact may start from the object, in
/// fingertip radii: its commanded fingertip point at most 3r from the surface (its cap
/// 2r clear of it, half as far again as Step B's release distance, Sec. 6.3.2). Nearer,
/// it is a calibration error in a grasp the scene says is there, and the finger starts
/// in contact (pressing, with [`TrackOptions::compensate_offsets`]); farther, a scene
/// error (the finger is not on the object): it is left out of the initial contacts, as
/// if unlisted, and Step B picks it up when it comes within r.
///
/// [`TrackOptions::compensate_offsets`]: crate::TrackOptions::compensate_offsets
pub const LISTED_CONTACT_REACH: f64 = 3.0;

/// The most sweeps an SVD may take (nalgebra's own default has no bound; a few tens
/// suffice for these 6 × 6 and 3n × 3n matrices).
const SVD_ITERATIONS: usize = 1000;

/// The first record: the object at the scene's pose, each taking-part finger in
/// contact when the scene lists it (and its commanded tip is within
/// [`LISTED_CONTACT_REACH`] r of the surface), or (no list) when its commanded tip is
/// within r of the surface.
pub(crate) fn initial_contacts(m: &TrackModel, d: &mut TrackState) {
    let r = m.scene.fingertip_radius;
    d.pose = m.scene.pose;
    d.virtual_joints = d.commanded_joints;
    for f in Finger::ALL {
        let i = f.index();
        let local = d.pose.inverse_transform_point(&d.commanded[i]);
        let sp = m.scene.object.closest(&local);
        let st = &mut d.fingers[i];
        *st = FingerState::default();
        let wanted = match m.scene.contacts {
            // Sec. 6.4.1: the scene's grasp, within reach of it.
            Some(list) => list[i] && sp.distance <= LISTED_CONTACT_REACH * r,
            None => sp.distance <= r,
        };
        if m.options.fingers[i] && wanted {
            st.contact = true;
            st.acquired = true;
            touch_at(st, &sp, r);
        }
    }
    // A listed finger that does not press is taken to press like the others, when the
    // offsets can make it do so; otherwise it pushes on nothing (Sec. 6.3.1).
    let assumed = if m.options.compensate_offsets { assumed_presses(m, d) } else { [None; 5] };
    balance_initial_contacts(m, d, &assumed);
    if m.options.compensate_offsets {
        initial_offsets(m, d, &assumed);
    }
    // Postures for the fingers in contact, and the fingertip contact points.
    d.start_virtual_joints = d.virtual_joints;
    d.start_pose = d.pose;
    place_virtual_fingers(m, d, true);
}

/// The commanded tips (object frame) that the listed fingers in contact which do not
/// press are taken to have (with [`TrackOptions::compensate_offsets`]): a finger the
/// scene lists is on the object (Sec. 6.4.1), so one whose commanded fingertip point
/// is r or more from the surface (within [`LISTED_CONTACT_REACH`] r: Step B's pick-up
/// distance missed, Sec. 6.3.2) is a calibration error of the glove, not a finger in
/// the air. It is taken to press as deep as the fingers that do press, on the average
/// (s̄ = the mean of r − sdf over them), along its normal where its commanded tip
/// projects: d = p + (r − s̄) n. The balance and the offsets then treat it as pressing
/// there, so its offset brings it in from the first record and the set stays balanced.
/// `None` for every other finger, and for all of them when no contact presses.
///
/// [`TrackOptions::compensate_offsets`]: crate::TrackOptions::compensate_offsets
fn assumed_presses(m: &TrackModel, d: &TrackState) -> [Option<Point3<f64>>; 5] {
    let r = m.scene.fingertip_radius;
    let mut assumed = [None; 5];
    let Some(listed) = m.scene.contacts else { return assumed };
    let sdf: [f64; 5] = d.commanded.map(|c| m.scene.object.sdf(&d.pose.inverse_transform_point(&c)));
    let (mut depth, mut pressing) = (0.0, 0usize);
    for i in 0..5 {
        if d.fingers[i].contact && sdf[i] < r {
            depth += r - sdf[i];
            pressing += 1;
        }
    }
    if pressing == 0 {
        return assumed;
    }
    let depth = depth / pressing as f64;
    for i in 0..5 {
        let f = &d.fingers[i];
        if f.contact && listed[i] && sdf[i] >= r {
            assumed[i] = Some(f.contact_obj + f.normal_obj * (r - depth));
        }
    }
    assumed
}

/// The initial contacts are placed so that the scene's pose is the equilibrium of the
/// first record's commanded tips (those of `assumed`, [`assumed_presses`], in place of
/// the commanded ones): the object starts at rest where the scene puts it
/// (Sec. 6.4.1 places the model's fingers "in the same grasp configuration as the
/// user's hand"). The commanded tips alone do not say where on the object the fingers
/// touch — the projection onto the offset surface is right only for a squeeze along
/// the normals — so each contact is moved along the offset surface, as little as
/// possible (minimum-norm Gauss–Newton from the projections), until the net spring
/// force and moment (Eq. 6-1, 6-2) at the scene's pose vanish. With three contacts
/// that is six equations in six unknowns; with more, the least displacement; with one
/// nothing is done (one finger cannot hold an object at rest). If a finger would move
/// by more than its commanded tip's depth, the projections are kept.
fn balance_initial_contacts(m: &TrackModel, d: &mut TrackState, assumed: &[Option<Point3<f64>>; 5]) {
    use nalgebra::{SMatrix, SVector};
    let r = m.scene.fingertip_radius;
    let shape = &m.scene.object;
    let mut idx = [0usize; 5];
    let mut n = 0;
    let mut comm = [Point3::origin(); 5];
    for i in 0..5 {
        comm[i] = assumed[i].unwrap_or_else(|| d.pose.inverse_transform_point(&d.commanded[i]));
        if d.fingers[i].contact && shape.sdf(&comm[i]) < r {
            idx[n] = i;
            n += 1;
        }
    }
    if n < 2 {
        return;
    }
    let scale = 1.0 / shape.bounding_radius().max(1.0);
    let base: [Point3<f64>; 5] = d.fingers.map(|f| f.tip_obj);
    let basis: [(Vector3<f64>, Vector3<f64>); 5] = d.fingers.map(|f| waldo_scene::tangent_basis(&f.normal_obj));
    let place = |k: usize, b: &SVector<f64, 10>| -> SurfacePoint {
        let i = idx[k];
        let (e1, e2) = basis[i];
        shape.closest(&(base[i] + e1 * b[2 * k] + e2 * b[2 * k + 1]))
    };
    let residual = |b: &SVector<f64, 10>| -> SVector<f64, 6> {
        let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
        for k in 0..n {
            let sp = place(k, b);
            let a = sp.point + sp.normal * r;
            let spring = comm[idx[k]] - a;
            force += spring;
            moment += a.coords.cross(&spring) * scale;
        }
        SVector::<f64, 6>::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
    };
    let mut b = SVector::<f64, 10>::zeros();
    let mut res = residual(&b);
    let start = res.norm();
    for _ in 0..20 {
        if res.norm() <= 1e-11 * (1.0 + start) {
            break;
        }
        let mut jac = SMatrix::<f64, 6, 10>::zeros();
        let h = 1e-6;
        for j in 0..2 * n {
            let mut bp = b;
            bp[j] += h;
            let mut bm = b;
            bm[j] -= h;
            jac.set_column(j, &((residual(&bp) - residual(&bm)) / (2.0 * h)));
        }
        // Minimum-norm step: Δ = −Jᵀ (J Jᵀ + εI)⁻¹ R (ε guards rank loss, e.g. the
        // moment about the line of two contacts, which is always zero).
        let jjt = jac * jac.transpose() + SMatrix::<f64, 6, 6>::identity() * 1e-12;
        // The SVD is iterative: bounded, so a matrix of extreme values cannot stall it.
        let Some(inv) = SVD::try_new(jjt, true, true, 5.0 * f64::EPSILON, SVD_ITERATIONS)
            .and_then(|s| s.pseudo_inverse(1e-10).ok())
        else {
            break;
        };
        let step = -(jac.transpose() * (inv * res));
        let next = b + step;
        let next_res = residual(&next);
        if !(next_res.norm() < res.norm()) {
            break;
        }
        b = next;
        res = next_res;
    }
    // Accept only a correction of the size of the squeeze: a finger moves along the
    // surface by no more than its commanded tip's depth into the offset surface (the
    // tangential part of a squeeze is smaller than the squeeze). A larger one means the
    // first record cannot be a grasp at rest here (a loose grip, a poor profile).
    let small = (0..n).all(|k| b[2 * k].hypot(b[2 * k + 1]) <= (r - shape.sdf(&comm[idx[k]])).max(0.0));
    if !small || !(res.norm() < start) {
        return;
    }
    for k in 0..n {
        let sp = place(k, &b);
        touch_at(&mut d.fingers[idx[k]], &sp, r);
    }
}

/// The offsets of [`TrackOptions::compensate_offsets`]: with w_f = d_comm − d_curr the
/// first record's spring displacements of the fingers in contact (base frame, at the
/// scene's pose), u = the nearest balanced set (Σ u_f = 0, Σ (d_curr − centroid) × u_f
/// = 0, the orthogonal projection of w onto that subspace: a squeeze), and the offset
/// o_f = w_f − u_f is subtracted from the finger's commanded tip from then on. A
/// consistent first record (already balanced) gives zero offsets. A listed finger
/// that does not press takes part with its assumed press ([`assumed_presses`]) in
/// place of w_f: u is projected from that, and its offset o_f = w_f − u_f takes its
/// commanded tip from where it is to there (a squeeze like the others').
fn initial_offsets(m: &TrackModel, d: &mut TrackState, assumed: &[Option<Point3<f64>>; 5]) {
    use nalgebra::{SMatrix, SVector};
    let mut idx = [0usize; 5];
    let mut n = 0;
    for i in 0..5 {
        if d.fingers[i].contact {
            idx[n] = i;
            n += 1;
        }
    }
    if n < 2 {
        return;
    }
    let tips: [Point3<f64>; 5] = d.fingers.map(|f| d.pose * f.tip_obj);
    let mut g = Vector3::zeros();
    for k in 0..n {
        g += tips[idx[k]].coords;
    }
    g /= n as f64;
    let scale = 1.0 / m.scene.object.bounding_radius().max(1.0);
    let mut jac = SMatrix::<f64, 6, 15>::zeros();
    let mut w = SVector::<f64, 15>::zeros();
    for k in 0..n {
        let i = idx[k];
        let lever = (tips[i].coords - g) * scale;
        for a in 0..3 {
            jac[(a, 3 * k + a)] = 1.0;
        }
        // moment rows: lever × u = [lever]× u
        let cx = lever.cross_matrix();
        for a in 0..3 {
            for b in 0..3 {
                jac[(3 + a, 3 * k + b)] = cx[(a, b)];
            }
        }
        let wf = match assumed[i] {
            Some(a) => d.pose * a - tips[i],
            None => d.commanded[i] - tips[i],
        };
        w.fixed_rows_mut::<3>(3 * k).copy_from(&wf);
    }
    let jjt = jac * jac.transpose();
    let Some(inv) =
        SVD::try_new(jjt, true, true, 5.0 * f64::EPSILON, SVD_ITERATIONS).and_then(|s| s.pseudo_inverse(1e-9).ok())
    else {
        return;
    };
    let unbalanced = jac.transpose() * (inv * (jac * w));
    for k in 0..n {
        let i = idx[k];
        let mut o = unbalanced.fixed_rows::<3>(3 * k).into_owned();
        if let Some(a) = assumed[i] {
            o += d.commanded[i] - d.pose * a; // from the commanded tip to the assumed one
        }
        d.offsets[i] = o;
        d.commanded[i] -= o;
        d.measured[i] -= o;
    }
}
