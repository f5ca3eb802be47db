//! A whole glove recording through the tracker: the `waldo track` command's library
//! side (spec `scene-and-trajectory.md`).
//!
//! One trajectory row per glove record, in file order: row k is the state after the
//! k-th record (`t` the record's time, or k/100 s when the recording has none). The
//! filter's time step is the difference of consecutive record times when positive,
//! else 1/100 s.

use std::time::Instant;

use waldo_hand::GloveRow;
use waldo_scene::{Trajectory, TrajectoryRow};

use crate::error::TrackError;
use crate::tracker::{step, StepRecord, TrackModel, TrackState, TrackStats};

/// The nominal glove rate's time step (s).
pub const NOMINAL_DT: f64 = 0.01;

/// A tracked recording.
#[derive(Debug, Clone)]
pub struct TrackRun {
    pub trajectory: Trajectory,
    /// Everything Step F published, per record.
    pub records: Vec<StepRecord>,
    pub stats: TrackStats,
    /// Wall time of the tracking steps alone, per record (µs).
    pub us_per_step: f64,
}

/// A step that failed, with the file line of its record.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {error}")]
pub struct RunError {
    pub line: u64,
    pub error: TrackError,
}

/// Track every row of a recording.
pub fn track_rows(model: &TrackModel, rows: &[GloveRow]) -> Result<TrackRun, RunError> {
    track_rows_with(model, rows, &mut |_, _, _| {})
}

/// [`track_rows`], calling `after_step(k, state, record)` after every record (a live
/// view, a progress display); its time is not counted in `us_per_step`.
pub fn track_rows_with(
    model: &TrackModel,
    rows: &[GloveRow],
    after_step: &mut dyn FnMut(usize, &TrackState, &StepRecord),
) -> Result<TrackRun, RunError> {
    let mut state = TrackState::new(model);
    let mut trajectory = Trajectory { rows: Vec::with_capacity(rows.len()) };
    let mut records = Vec::with_capacity(rows.len());
    let mut prev_t: Option<f64> = None;
    let mut busy = 0.0;
    for (k, row) in rows.iter().enumerate() {
        let t = row.t.unwrap_or(k as f64 / 100.0);
        let dt = match prev_t {
            Some(p) if t - p > 0.0 && (t - p).is_finite() => t - p,
            _ => NOMINAL_DT,
        };
        prev_t = Some(t);
        let start = Instant::now();
        step(model, &mut state, &row.record, dt).map_err(|error| RunError { line: row.line, error })?;
        busy += start.elapsed().as_secs_f64();
        let rec = state.record();
        after_step(k, &state, &rec);
        trajectory.rows.push(TrajectoryRow { t, pose: rec.pose, contacts: rec.contacts });
        records.push(rec);
    }
    let us_per_step = if rows.is_empty() { 0.0 } else { busy * 1e6 / rows.len() as f64 };
    Ok(TrackRun { trajectory, records, stats: state.stats, us_per_step })
}
