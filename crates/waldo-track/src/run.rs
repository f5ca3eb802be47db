//! A whole glove recording through the tracker: the `waldo track` command's library
//! side (docs/formats.md).
//!
//! One trajectory row per glove record, in file order: row k is the state after the
//! k-th record (`t` the record's time, or k/100 s when the recording has none). The
//! filter's time step is the difference of consecutive record times when positive,
//! else 1/100 s.

use std::time::Instant;

use waldo_hand::{GloveRecord, GloveRow, SENSOR_COUNT};
use waldo_scene::{Trajectory, TrajectoryRow};

use crate::error::TrackError;
use crate::model::TrackModel;
use crate::state::{StepRecord, TrackState, TrackStats};
use crate::step::step;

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

/// The time of the k-th row: its own, or k / 100 s when the recording has none (docs/formats.md).
fn record_time(row: &GloveRow, k: usize) -> f64 {
    row.t.unwrap_or(k as f64 / 100.0)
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
    state.start_record = start_record(rows, model.options.start_window_s);
    let mut trajectory = Trajectory { rows: Vec::with_capacity(rows.len()) };
    let mut records = Vec::with_capacity(rows.len());
    let mut prev_t: Option<f64> = None;
    let mut busy = 0.0;
    for (k, row) in rows.iter().enumerate() {
        let t = record_time(row, k);
        if let Some(previous) = prev_t.filter(|p| t < *p) {
            return Err(RunError { line: row.line, error: TrackError::TimeBackwards { t, previous } });
        }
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

/// The t value above which a sensor's slope over the start window means motion. Not 3:
/// quantised sensors that flip between two steps are far from Gaussian, and with 22
/// sensors a 3 flags about one still start in four on the simulated wearer.
pub const START_STILL_T: f64 = 5.0;

/// The fewest records [`start_record`] averages.
const START_MIN_RECORDS: usize = 5;

/// The start of a recording for [`TrackState::start_record`]: the mean of the records
/// within `window_s` seconds of the first (times as in [`track_rows`]), when the hand
/// holds still over them; otherwise `None` (the first record's own start).
///
/// Still means, for every sensor, that its least-squares slope over the window differs
/// from zero by at most [`START_STILL_T`] standard errors, and that no record lies
/// farther from the mean than [`START_STILL_T`] times the noise estimated from the
/// successive differences. A noise-free record has no noise, so any motion at all
/// counts: such a record, or one that moves from its start, starts as before. The
/// window ends early where time runs backwards. With fewer than
/// [`START_MIN_RECORDS`] records in the window, or `window_s` ≤ 0, `None`.
pub fn start_record(rows: &[GloveRow], window_s: f64) -> Option<GloveRecord> {
    if !(window_s > 0.0) || rows.is_empty() {
        return None;
    }
    let time = |k: usize| record_time(&rows[k], k);
    let t0 = time(0);
    // The window: the records from the first while time runs forward and stays within it.
    let mut n = 0;
    while n < rows.len() && time(n) - t0 <= window_s + 1e-9 && (n == 0 || time(n) >= time(n - 1)) {
        n += 1;
    }
    if n < START_MIN_RECORDS {
        return None;
    }
    let nf = n as f64;
    let t_mean = (0..n).map(|k| time(k) - t0).sum::<f64>() / nf;
    let stt: f64 = (0..n).map(|k| (time(k) - t0 - t_mean).powi(2)).sum();
    if !(stt > 0.0 && stt.is_finite()) {
        return None;
    }
    let mut mean = GloveRecord([0.0; SENSOR_COUNT]);
    for s in 0..SENSOR_COUNT {
        let v = |k: usize| rows[k].record.0[s];
        let m = (0..n).map(v).sum::<f64>() / nf;
        let sty: f64 = (0..n).map(|k| (time(k) - t0 - t_mean) * (v(k) - m)).sum();
        let slope = sty / stt;
        let sse: f64 = (0..n).map(|k| (v(k) - m - slope * (time(k) - t0 - t_mean)).powi(2)).sum();
        let se = (sse / (nf - 2.0) / stt).sqrt();
        if !(m.is_finite() && slope.is_finite() && se.is_finite()) || slope.abs() > START_STILL_T * se {
            return None;
        }
        // The noise from successive differences (white noise: their mean square is 2σ²),
        // and no record farther from the mean than START_STILL_T of it: a movement out
        // and back, or one that begins late in the window, has a slope of nearly zero
        // but smooth steps much smaller than its excursion.
        let d2: f64 = (1..n).map(|k| (v(k) - v(k - 1)).powi(2)).sum();
        let sigma = (d2 / (2.0 * (nf - 1.0))).sqrt();
        let spread = (0..n).map(|k| (v(k) - m).abs()).fold(0.0, f64::max);
        // (The mean of equal values may differ from them in the last place.)
        let rounding = 8.0 * f64::EPSILON * m.abs().max(f64::MIN_POSITIVE);
        if !sigma.is_finite() || spread > START_STILL_T * sigma + rounding {
            return None;
        }
        mean.0[s] = m;
    }
    Some(mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows every 10 ms with sensor values `f(k, sensor)`.
    fn rows(n: usize, f: impl Fn(usize, usize) -> f64) -> Vec<GloveRow> {
        (0..n)
            .map(|k| {
                let mut r = GloveRecord([0.0; SENSOR_COUNT]);
                for s in 0..SENSOR_COUNT {
                    r.0[s] = f(k, s);
                }
                GloveRow { record: r, t: Some(k as f64 * 0.01), pair: None, separation_mm: None, line: k as u64 + 2 }
            })
            .collect()
    }

    /// Zero-mean noise of unit variance, deterministic in (k, s): a sum of 12 uniforms.
    fn noise(k: usize, s: usize) -> f64 {
        let mut x =
            (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (s as u64 + 1).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        let mut sum = 0.0;
        for _ in 0..12 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            sum += (x >> 11) as f64 / (1u64 << 53) as f64;
        }
        sum - 6.0
    }

    #[test]
    fn a_still_noisy_start_is_averaged_and_a_moving_one_is_not() {
        let level = |s: usize| 0.3 + 0.01 * s as f64;
        // Still and noisy: the mean of the window's 21 records, nearer the level than
        // the first record is.
        let still = rows(200, |k, s| level(s) + 0.004 * noise(k, s));
        let m = start_record(&still, 0.2).expect("a still start is averaged");
        let err = |r: &GloveRecord| (0..SENSOR_COUNT).map(|s| (r.0[s] - level(s)).powi(2)).sum::<f64>().sqrt();
        assert!(err(&m) < 0.5 * err(&still[0].record), "mean {} vs first {}", err(&m), err(&still[0].record));
        assert_eq!(m.0[3], (0..21).map(|k| still[k].record.0[3]).sum::<f64>() / 21.0);
        // Noise-free and still: the first record itself (to rounding).
        let flat = rows(50, |_, s| level(s));
        let m = start_record(&flat, 0.2).unwrap();
        assert!((0..SENSOR_COUNT).all(|s| (m.0[s] - level(s)).abs() < 1e-15));
        // Noise-free and moving, however slowly: the first record's own start.
        assert!(start_record(&rows(50, |k, s| level(s) + 1e-6 * (k * (s == 7) as usize) as f64), 0.2).is_none());
        // Moving under the same noise: a drift of 0.02 over the window is seen.
        assert!(start_record(
            &rows(200, |k, s| level(s) + 0.004 * noise(k, s) + 0.1 * k as f64 * 0.01 * (s == 5) as u8 as f64),
            0.2
        )
        .is_none());
        // A movement out and back, or a late one, has no slope to speak of but is seen.
        let bump = |k: usize| {
            if (7..14).contains(&k) {
                0.3 * (std::f64::consts::PI * (k - 6) as f64 / 8.0).sin()
            } else {
                0.0
            }
        };
        assert!(start_record(&rows(200, |k, s| level(s) + 0.004 * noise(k, s) + bump(k) * (s == 4) as u8 as f64), 0.2)
            .is_none());
        assert!(start_record(&rows(50, |k, s| level(s) + bump(k) * (s == 4) as u8 as f64), 0.2).is_none());
        assert!(start_record(
            &rows(50, |k, s| level(s) + if k >= 19 { 0.01 * (k - 18) as f64 } else { 0.0 } * (s == 9) as u8 as f64),
            0.2
        )
        .is_none());
        // Time that runs backwards ends the window.
        let mut back = still.clone();
        back[3].t = Some(-1.0);
        assert!(start_record(&back, 0.2).is_none());
        // Too short a window, or none.
        assert!(start_record(&still[..4], 0.2).is_none());
        assert!(start_record(&still, 0.0).is_none());
        assert!(start_record(&still, 0.03).is_none());
        assert!(start_record(&[], 0.2).is_none());
    }
}
