//! Re-zero: a calibrated profile brought to a later session of the glove.
//!
//! Taking the glove off and putting it on again moves every sensor by a degree or
//! three, and a glove drifts as it warms: a constant shift of each raw value, which the
//! profile's offsets (θ in θ + g·s, Eq. 4-12, B-3) take up exactly. A pose the person
//! can repeat tells the shift without knowing the pose's angles: the flat hand on a
//! table, recorded once at the end of the calibration session (the reference) and again
//! at the start of the new one. With r̄ and n̄ the mean raw records of the two, each
//! offset moves so that the new session's flat hand decodes to the reference's joint
//! angles, J(p′, n̄) = J(p, r̄); the gains, cross gains and lengths stay. For any
//! record s then J(p′, s + n̄ − r̄) = J(p, s): a pure shift is removed entirely, and
//! what the flat hand does not repeat (about 0.5° at the fingers, 1.5° at the thumb)
//! is what is left.

use waldo_hand::{GloveRecord, GloveRow, HandProfile, Sensor, SENSOR_COUNT};

use crate::error::CalibError;

/// The largest spread (standard deviation, degrees under the profile's gains) of a
/// sensor over a flat-hand recording: more, and the hand was not held still.
pub const MAX_FLAT_SPREAD_DEG: f64 = 2.0;

/// What a re-zero did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RezeroReport {
    /// Records averaged in the reference and in the new flat hand.
    pub reference_records: usize,
    pub records: usize,
    /// Each joint's change of offset (degrees), named as the profile's parameters.
    pub shifts_deg: Vec<(String, f64)>,
    /// The largest |change| (degrees).
    pub max_shift_deg: f64,
    /// The largest spread of a sensor over either recording (degrees).
    pub max_spread_deg: f64,
}

fn mean_and_spread(p: &HandProfile, rows: &[GloveRow], what: &str) -> Result<(GloveRecord, f64), CalibError> {
    if rows.is_empty() {
        return Err(CalibError::Rezero(format!("the {what} flat hand has no records")));
    }
    let n = rows.len() as f64;
    let mut mean = [0.0; SENSOR_COUNT];
    for r in rows {
        for k in 0..SENSOR_COUNT {
            mean[k] += r.record.0[k] / n;
        }
    }
    let gains = waldo_hand::sensor_gains(p);
    let mut worst = (0.0f64, 0usize);
    for k in 0..SENSOR_COUNT - 3 {
        let var = rows.iter().map(|r| (r.record.0[k] - mean[k]).powi(2)).sum::<f64>() / n;
        let deg = (var.sqrt() * gains[k]).to_degrees();
        if deg > worst.0 {
            worst = (deg, k);
        }
    }
    if worst.0 > MAX_FLAT_SPREAD_DEG || !worst.0.is_finite() {
        return Err(CalibError::Rezero(format!(
            "the {what} flat hand was not held still: sensor {} spreads by {:.1}° (at most {MAX_FLAT_SPREAD_DEG}°)",
            Sensor::ALL[worst.1].name(),
            worst.0
        )));
    }
    Ok((GloveRecord(mean), worst.0))
}

/// The profile `p` (calibrated in the session of `reference`) re-zeroed for the
/// session of `now`: both are recordings of the flat hand held still.
pub fn rezero(
    p: &HandProfile,
    reference: &[GloveRow],
    now: &[GloveRow],
) -> Result<(HandProfile, RezeroReport), CalibError> {
    p.validate().map_err(|source| CalibError::Profile { what: "the calibrated", source })?;
    let (r, spread_r) = mean_and_spread(p, reference, "reference")?;
    let (n, spread_n) = mean_and_spread(p, now, "new")?;
    let out = shift_offsets(p, &r, &n);
    out.validate().map_err(|source| CalibError::Profile { what: "the re-zeroed", source })?;
    let mut shifts = Vec::new();
    for id in waldo_hand::ParamId::all() {
        let d = out.param(id) - p.param(id);
        if d != 0.0 {
            shifts.push((id.to_string(), d.to_degrees()));
        }
    }
    let max_shift_deg = shifts.iter().map(|(_, d)| d.abs()).fold(0.0, f64::max);
    let report = RezeroReport {
        reference_records: reference.len(),
        records: now.len(),
        shifts_deg: shifts,
        max_shift_deg,
        max_spread_deg: spread_r.max(spread_n),
    };
    Ok((out, report))
}

/// The profile whose offsets take up a raw shift n − r of every sensor:
/// J(p′, s + n − r) = J(p, s) for every record s.
pub fn shift_offsets(p: &HandProfile, r: &GloveRecord, n: &GloveRecord) -> HandProfile {
    use Sensor::*;
    let d = |s: Sensor| n.get(s) - r.get(s);
    let mut q = *p;
    let t = &mut q.thumb;
    let (dtr, dabd) = (d(ThumbRotation), d(ThumbIndexAbduction));
    // B-3: each thumb joint is affine in the TR and ABD sensors.
    t.offset.tr -= t.gain.tr * dtr + t.cross.tr_abd * dabd;
    t.offset.abd -= t.gain.abd * dabd + t.cross.abd_tr * dtr;
    t.offset.mctwist -= t.cross.mctwist_abd * dabd + t.cross.mctwist_tr * dtr;
    t.offset.mpj -= t.gain.mpj * d(ThumbMpj);
    t.offset.ij -= t.gain.ij * d(ThumbIj);
    for (k, f) in [&mut q.index, &mut q.middle, &mut q.ring, &mut q.pinky].into_iter().enumerate() {
        let [m, pi, di] = Sensor::flexion(k);
        f.offset.mpj -= f.gain.mpj * d(m);
        f.offset.pij -= f.gain.pij * d(pi);
        f.offset.dij -= f.gain.dij * d(di);
    }
    // Sec. 4.2.2.2: the ring's abduction is absolute, the others chain from it.
    let dpr = d(PinkyRingAbduction);
    q.ring.offset.abd -= q.ring.gain.abd * dpr;
    q.middle.offset.abd -= q.middle.gain.abd * d(RingMiddleAbduction);
    q.index.offset.abd -= q.index.gain.abd * d(MiddleIndexAbduction);
    q.pinky.offset.abd -= q.pinky.gain.abd * dpr;
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use waldo_hand::{joints_from_sensors as decode, HandJoints};

    fn profile() -> HandProfile {
        let mut p = HandProfile::default();
        p.thumb.cross.tr_abd = 0.12;
        p.thumb.cross.abd_tr = -0.08;
        p.thumb.cross.mctwist_abd = 0.3;
        p.thumb.cross.mctwist_tr = -0.2;
        p.ring.gain.abd = 0.9;
        p.pinky.gain.abd = 1.3;
        p
    }

    fn joints_vec(j: &HandJoints) -> Vec<f64> {
        let t = j.thumb;
        let mut v = vec![t.tr, t.abd, t.mctwist, t.mpj, t.ij];
        for f in j.fingers {
            v.extend([f.abd, f.mpj, f.pij, f.dij]);
        }
        v
    }

    proptest! {
        #[test]
        fn a_pure_shift_is_removed_for_every_record(
            s in prop::array::uniform22(-2.0f64..2.0),
            shift in prop::array::uniform22(-0.1f64..0.1),
        ) {
            let p = profile();
            let r = GloveRecord([0.3; SENSOR_COUNT]);
            let mut n = r;
            let mut moved = GloveRecord(s);
            for k in 0..SENSOR_COUNT {
                n.0[k] += shift[k];
                moved.0[k] += shift[k];
            }
            let q = shift_offsets(&p, &r, &n);
            let (a, b) = (joints_vec(&decode(&q, &moved)), joints_vec(&decode(&p, &GloveRecord(s))));
            for (x, y) in a.iter().zip(&b) {
                prop_assert!((x - y).abs() < 1e-12, "{x} vs {y}");
            }
        }
    }

    fn rows(rec: GloveRecord, n: usize, wobble: f64) -> Vec<GloveRow> {
        (0..n)
            .map(|k| {
                let mut r = rec;
                r.0[5] += if k % 2 == 0 { wobble } else { -wobble };
                GloveRow { t: Some(k as f64 * 0.01), pair: None, separation_mm: None, record: r, line: k as u64 + 2 }
            })
            .collect()
    }

    #[test]
    fn the_new_flat_hand_decodes_to_the_reference_and_unsteady_hands_are_refused() {
        let p = profile();
        let r = GloveRecord([0.2; SENSOR_COUNT]);
        let mut n = r;
        n.0[0] += 0.05;
        n.0[4] -= 0.03;
        let (q, report) = rezero(&p, &rows(r, 50, 0.001), &rows(n, 50, 0.001)).unwrap();
        let (a, b) = (joints_vec(&decode(&q, &n)), joints_vec(&decode(&p, &r)));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9);
        }
        assert!((report.max_shift_deg - (0.05f64).to_degrees()).abs() < 0.3, "{report:?}");
        let e = rezero(&p, &rows(r, 50, 0.001), &rows(n, 50, 0.2)).unwrap_err().to_string();
        assert!(e.contains("not held still") && e.contains("index_pij"), "{e}");
        let e = rezero(&p, &[], &rows(n, 5, 0.0)).unwrap_err().to_string();
        assert!(e.contains("no records"), "{e}");
    }
}
