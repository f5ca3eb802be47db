//! Force regulation (Sec. 5.1.2.2, Figure 5-3): the operator holds 2.5 N on the acrylic
//! block for 20 s, with the monitor showing the sensed force at 10 Hz, with the
//! CyberGrasp's feedback and without it. The statistic is the thesis's: the standard
//! deviation of the force over the operator's most consistent five-second span, and the
//! mean force there.

use serde::Serialize;

use super::{trial, Subject};
use crate::error::TeleopError;
use crate::log::LogRow;
use crate::mapping::MappingKind;
use crate::object::ObjectSpec;
use crate::operator::Behaviour;

pub const TARGET_N: f64 = 2.5;
pub const SECONDS: f64 = 20.0;
pub const SPAN_S: f64 = 5.0;

/// One condition's figures over the operators.
#[derive(Debug, Clone, Serialize)]
pub struct ForceRow {
    pub feedback: bool,
    pub operators: usize,
    /// The lowest and the mean of the operators' best five-second standard deviations.
    pub best_sd_n: f64,
    pub mean_best_sd_n: f64,
    /// The mean over operators of |mean force − 2.5 N| in their best span.
    pub mean_offset_n: f64,
}

/// The most consistent span of `rows` (the force the robot applies: the mean of the two
/// fingertips' sensed magnitudes): (standard deviation, mean), spans stepped by 0.1 s.
pub fn best_span(rows: &[LogRow], span_ticks: usize) -> (f64, f64) {
    let f: Vec<f64> = rows.iter().map(LogRow::display_force).collect();
    let mut best = (f64::INFINITY, 0.0);
    let mut start = 0;
    while start + span_ticks <= f.len() {
        let w = &f[start..start + span_ticks];
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        let var = w.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (w.len() - 1) as f64;
        if var.sqrt() < best.0 {
            best = (var.sqrt(), mean);
        }
        start += 100;
    }
    best
}

/// Run the protocol on `operators` simulated operators, both conditions.
pub fn run(operators: usize, seed: u64) -> Result<Vec<ForceRow>, TeleopError> {
    let mut out = Vec::new();
    for feedback in [true, false] {
        let (mut best, mut sum, mut off) = (f64::INFINITY, 0.0, 0.0);
        for k in 0..operators {
            let subject = Subject::new(seed, k)?;
            let t = trial(
                &subject,
                seed.wrapping_mul(31).wrapping_add(k as u64 * 2 + u64::from(feedback)),
                ObjectSpec::rigid_block(75.0),
                Behaviour::Regulate { target_n: TARGET_N },
                feedback,
                MappingKind::Distance,
                SECONDS,
                true,
            )?;
            let (sd, mean) = best_span(&t.rows, (SPAN_S * 1000.0) as usize);
            best = best.min(sd);
            sum += sd;
            off += (mean - TARGET_N).abs();
        }
        let n = operators.max(1) as f64;
        out.push(ForceRow { feedback, operators, best_sd_n: best, mean_best_sd_n: sum / n, mean_offset_n: off / n });
    }
    Ok(out)
}
