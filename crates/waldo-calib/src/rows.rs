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
    /// The row's fitted residual from the closure Δd = d_T − d_f, with the matrix that
    /// maps ∂Δd to ∂residual (`None`: the identity). A pinch: Δd itself. A rod of length
    /// s: the scalar ‖Δd‖ − s in the first component (the others 0), mapped by e₁uᵀ,
    /// u = Δd/‖Δd‖; the same cost as the vector Δd − s·u, which the report shows
    /// ([`Sample::error`]).
    ///
    /// The vector form's own derivative, I − (s/‖Δd‖)(I − u uᵀ), grows as s/‖Δd‖: a rod
    /// row whose tips come near each other got a Jacobian row without bound, which took
    /// the Marquardt scale of every column (a row at 1e-10 mm gave the scaled Jacobian a
    /// singular value ratio of 3.7e-14, a false rank loss), and a Gauss–Newton curvature
    /// across the rod that grows without bound where the true one is negative (the cost
    /// (‖Δd‖ − s)² peaks at Δd = 0), so that the fit walked onto Δd = 0 instead of past
    /// it. The scalar's map has norm 1 whatever ‖Δd‖. At Δd = 0 exactly, where ‖Δd‖ has
    /// no derivative, the residual is −s and the row's derivative is taken as 0.
    #[inline]
    pub(crate) fn residual(&self, d: &Vector3<f64>) -> (Vector3<f64>, Option<Matrix3<f64>>) {
        if self.separation == 0.0 {
            return (*d, None);
        }
        let r = d.norm();
        let e = Vector3::new(r - self.separation, 0.0, 0.0);
        if r == 0.0 {
            return (e, Some(Matrix3::zeros()));
        }
        let mut map = Matrix3::zeros();
        map.set_row(0, &(d / r).transpose());
        (e, Some(map))
    }

    /// The row's error vector as reported (`delta_mm`, docs/commands.md): Δd for a pinch,
    /// Δd − s·Δd/‖Δd‖ (the closure less the rod, along it) for a rod of length s; its
    /// norm is the fitted residual's. At Δd = 0 the rod has no direction and the error
    /// is the fitted residual (−s, 0, 0).
    pub(crate) fn error(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let r = d.norm();
        if self.separation == 0.0 {
            *d
        } else if r == 0.0 {
            Vector3::new(-self.separation, 0.0, 0.0)
        } else {
            d - d * (self.separation / r)
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rod_residual_has_a_bounded_derivative_near_zero_closure() {
        let s = Sample { record: GloveRecord::default(), pair: Finger::Index, line: 2, separation: 12.5 };
        for r in [30.0, 12.5, 1.0, 1e-10, 1e-100] {
            let d = Vector3::new(2.0, -1.0, 2.0) * (r / 3.0);
            let (e, map) = s.residual(&d);
            let map = map.expect("a rod row maps the closure's derivative");
            // The cost is (‖Δd‖ − s)², the reported error the closure less the rod.
            assert!((e.norm() - (d.norm() - 12.5).abs()).abs() < 1e-12, "{r}: {e}");
            assert!((s.error(&d).norm() - e.norm()).abs() < 1e-12, "{r}");
            assert!((map.norm() - 1.0).abs() < 1e-12, "{r}: ‖map‖ = {}", map.norm());
        }
        let (e, map) = s.residual(&Vector3::zeros());
        assert_eq!((e, map), (Vector3::new(-12.5, 0.0, 0.0), Some(Matrix3::zeros())));
        let pinch = Sample { separation: 0.0, ..s };
        let d = Vector3::new(1.0, 2.0, 3.0);
        assert_eq!(pinch.residual(&d), (d, None));
        assert_eq!(pinch.error(&d), d);
    }
}
