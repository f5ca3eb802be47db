//! The rows a calibration uses: each paired glove record, its pair and, for a rod, the
//! known separation; the closure residual of a row (Eq. 4-2, B-11, less the rod's length
//! for a separation row) and what to say when a row's closure cannot be computed.

use nalgebra::{Matrix3, Vector3};
use waldo_hand::{forward_kinematics_record, Finger, GloveRecord, GloveRow, HandData, HandModel};

use crate::error::CalibError;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Sample {
    pub(crate) record: GloveRecord,
    pub(crate) pair: Finger,
    pub(crate) line: u64,
    /// The known thumb–pair separation (mm): 0 for a pinch, a rod's length in a
    /// separation row (Figure 4-2), which makes the hand's scale observable.
    pub(crate) separation: f64,
}

impl Sample {
    /// The row's residual from the closure Δd = d_T − d_f: Δd itself for a pinch, and
    /// Δd − s·Δd/‖Δd‖ (the closure less the rod) for a rod of length s; with the
    /// matrix that maps ∂Δd to ∂residual, I − (s/‖Δd‖)(I − u uᵀ), u = Δd/‖Δd‖.
    #[inline]
    pub(crate) fn residual(&self, d: &Vector3<f64>) -> (Vector3<f64>, Option<Matrix3<f64>>) {
        let r = d.norm();
        if self.separation == 0.0 || r == 0.0 {
            return (*d, None);
        }
        let u = d / r;
        let k = self.separation / r;
        (d - u * self.separation, Some(Matrix3::identity() * (1.0 - k) + u * u.transpose() * k))
    }
}

/// The pairs to calibrate and the rows that go with them.
pub(crate) fn choose_rows(
    rows: &[GloveRow],
    asked: Option<&[Finger]>,
) -> Result<(Vec<Finger>, Vec<Sample>, usize), CalibError> {
    let present: Vec<Finger> =
        Finger::PARALLEL.into_iter().filter(|f| rows.iter().any(|r| r.pair == Some(*f))).collect();
    let pairs: Vec<Finger> = match asked {
        None => present.clone(),
        Some(a) => {
            for f in a {
                if *f == Finger::Thumb {
                    return Err(CalibError::BadParam {
                        name: "thumb".into(),
                        why: "the thumb is in every pair; pairs are index, middle or ring".into(),
                    });
                }
                if !present.contains(f) {
                    return Err(CalibError::PairMissing { pair: *f });
                }
            }
            Finger::PARALLEL.into_iter().filter(|f| a.contains(f)).collect()
        }
    };
    if pairs.contains(&Finger::Pinky) {
        let line = rows.iter().find(|r| r.pair == Some(Finger::Pinky)).map_or(0, |r| r.line);
        return Err(CalibError::PinkyPair { line });
    }
    if pairs.is_empty() {
        return Err(CalibError::NoPairs);
    }
    let used: Vec<Sample> = rows
        .iter()
        .filter_map(|r| match r.pair {
            Some(f) if pairs.contains(&f) => {
                Some(Sample { record: r.record, pair: f, line: r.line, separation: r.separation_mm.unwrap_or(0.0) })
            }
            _ => None,
        })
        .collect();
    let skipped = rows.len() - used.len();
    Ok((pairs, used, skipped))
}

/// What is not finite about the thumb–`pair` closure of one record under `model` (a
/// fingertip, the closure, or the closure being too large to square), or `None`. Leaves
/// the record's forward kinematics in `data`.
pub(crate) fn non_finite_closure(
    model: &HandModel,
    data: &mut HandData,
    record: &GloveRecord,
    pair: Finger,
) -> Option<String> {
    forward_kinematics_record(model, data, record);
    for f in [Finger::Thumb, pair] {
        if !data.tip(f).iter().all(|v| v.is_finite()) {
            return Some(format!("a non-finite {} fingertip", f.name()));
        }
    }
    let d = data.tip(Finger::Thumb) - data.tip(pair);
    if !d.iter().all(|v| v.is_finite()) {
        return Some(format!("a non-finite thumb–{} closure", pair.name()));
    }
    if !d.norm_squared().is_finite() {
        return Some(format!("a thumb–{} closure too large to square ({:.1e} mm)", pair.name(), d.amax()));
    }
    None
}

/// Where a row is, for messages: its line of the recording, or (a row not read from a
/// file) its place among the rows used.
pub(crate) fn row_place(line: u64, k: usize) -> String {
    if line > 0 {
        format!("on line {line} of the recording")
    } else {
        format!("in row {} of those used (it has no line in a file)", k + 1)
    }
}
