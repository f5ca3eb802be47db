//! The protocol of the timed tasks of Sec. 5.2.4 (block stacking, knob turning): each
//! subject performs the task twelve times, six with force feedback and six without, in
//! the pattern AAAA-BBBB-AA-BB, A the mode a coin chooses per subject; the analysis takes
//! each subject's best (fastest successful) run under each condition, the ratio of the
//! best time without feedback to the best time with it, its mean over subjects with a
//! bootstrap 95 % confidence interval, and the failures per condition (Figures 5-5, 5-7).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The pattern of Sec. 5.2.4: `true` where the subject's first mode (A) is used.
pub const PATTERN: [bool; TRIALS] = [true, true, true, true, false, false, false, false, true, true, false, false];

/// Bootstrap resamples of the subjects.
pub const RESAMPLES: usize = 10_000;

/// Trials per operator (Sec. 5.2.4): the pattern's length.
pub const TRIALS: usize = 12;

/// Whether feedback is on in each of the twelve trials of a subject who starts with
/// feedback `first_on`.
pub fn order(first_on: bool) -> [bool; TRIALS] {
    PATTERN.map(|a| a == first_on)
}

/// One trial: its condition, and its completion time (s), or why it failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimedTrial {
    pub feedback: bool,
    pub seconds: Option<f64>,
    pub failure: Option<String>,
}

impl TimedTrial {
    pub fn done(feedback: bool, seconds: f64) -> Self {
        TimedTrial { feedback, seconds: Some(seconds), failure: None }
    }
    pub fn failed(feedback: bool, why: impl Into<String>) -> Self {
        TimedTrial { feedback, seconds: None, failure: Some(why.into()) }
    }
}

/// One subject's twelve trials and their best runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SubjectRuns {
    pub subject: usize,
    pub first_feedback: bool,
    pub trials: Vec<TimedTrial>,
    /// The fastest successful run with feedback and without (s).
    pub best_on_s: Option<f64>,
    pub best_off_s: Option<f64>,
    /// best_off / best_on (Figures 5-5a, 5-7a: below 1, faster without feedback).
    pub ratio: Option<f64>,
}

impl SubjectRuns {
    pub fn new(subject: usize, first_feedback: bool, trials: Vec<TimedTrial>) -> Self {
        let best = |on: bool| {
            trials.iter().filter(|t| t.feedback == on).filter_map(|t| t.seconds).min_by(|a, b| a.total_cmp(b))
        };
        let (best_on_s, best_off_s) = (best(true), best(false));
        let ratio = match (best_on_s, best_off_s) {
            (Some(on), Some(off)) if on > 0.0 => Some(off / on),
            _ => None,
        };
        SubjectRuns { subject, first_feedback, trials, best_on_s, best_off_s, ratio }
    }

    /// Failed trials in the condition `on` (feedback on or off).
    pub fn failures(&self, on: bool) -> usize {
        self.trials.iter().filter(|t| t.feedback == on && t.seconds.is_none()).count()
    }

    fn count(&self, on: bool) -> usize {
        self.trials.iter().filter(|t| t.feedback == on).count()
    }
}

/// The analysis over the subjects.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimedSummary {
    pub subjects: usize,
    /// Subjects with a successful run in both conditions (those with a ratio).
    pub with_ratio: usize,
    /// The mean time ratio (without / with feedback) and its bootstrap 95 % interval.
    pub mean_ratio: Option<f64>,
    pub ratio_ci95: Option<[f64; 2]>,
    /// Failed trials and trials, with feedback and without.
    pub failures_on: usize,
    pub failures_off: usize,
    pub trials_on: usize,
    pub trials_off: usize,
    /// The share of bootstrap resamples of the subjects in which trials without feedback
    /// fail no more often than with it (the thesis's "α" for "more failures without").
    pub failure_alpha: f64,
    /// The mean first-trial time of the subjects who began with feedback and of those
    /// who began without (s; successful first trials only).
    pub first_trial_on_s: Option<f64>,
    pub first_trial_off_s: Option<f64>,
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// The percentile bootstrap 95 % interval of the mean of `v`, `RESAMPLES` resamples.
pub fn bootstrap_mean_ci(v: &[f64], rng: &mut ChaCha8Rng) -> Option<[f64; 2]> {
    if v.is_empty() {
        return None;
    }
    let mut means: Vec<f64> = (0..RESAMPLES)
        .map(|_| (0..v.len()).map(|_| v[rng.gen_range(0..v.len())]).sum::<f64>() / v.len() as f64)
        .collect();
    means.sort_by(|a, b| a.total_cmp(b));
    let at = |p: f64| means[((p * (RESAMPLES - 1) as f64).round() as usize).min(RESAMPLES - 1)];
    Some([at(0.025), at(0.975)])
}

/// Summarise the subjects' runs (`rng` for the bootstrap).
pub fn summarise(subjects: &[SubjectRuns], rng: &mut ChaCha8Rng) -> TimedSummary {
    let ratios: Vec<f64> = subjects.iter().filter_map(|s| s.ratio).collect();
    let sum = |f: &dyn Fn(&SubjectRuns) -> usize| subjects.iter().map(f).sum::<usize>();
    let mut no_worse = 0usize;
    if !subjects.is_empty() {
        for _ in 0..RESAMPLES {
            let (mut fo, mut no, mut ff, mut nf) = (0, 0, 0, 0);
            for _ in 0..subjects.len() {
                let s = &subjects[rng.gen_range(0..subjects.len())];
                fo += s.failures(true);
                no += s.count(true);
                ff += s.failures(false);
                nf += s.count(false);
            }
            let rate = |f: usize, n: usize| if n == 0 { 0.0 } else { f as f64 / n as f64 };
            if rate(ff, nf) <= rate(fo, no) {
                no_worse += 1;
            }
        }
    }
    let first = |on: bool| {
        mean(
            subjects.iter().filter(|s| s.first_feedback == on).filter_map(|s| s.trials.first().and_then(|t| t.seconds)),
        )
    };
    TimedSummary {
        subjects: subjects.len(),
        with_ratio: ratios.len(),
        mean_ratio: mean(ratios.iter().copied()),
        ratio_ci95: bootstrap_mean_ci(&ratios, rng),
        failures_on: sum(&|s| s.failures(true)),
        failures_off: sum(&|s| s.failures(false)),
        trials_on: sum(&|s| s.count(true)),
        trials_off: sum(&|s| s.count(false)),
        failure_alpha: if subjects.is_empty() { 1.0 } else { no_worse as f64 / RESAMPLES as f64 },
        first_trial_on_s: first(true),
        first_trial_off_s: first(false),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_pattern_is_six_and_six_with_a_late_trial_of_each() {
        for first in [true, false] {
            let o = order(first);
            assert_eq!(o.iter().filter(|on| **on).count(), 6);
            assert_eq!(o[0], first);
            assert_eq!(&o[..4], &[first; 4]);
            assert_eq!(&o[4..8], &[!first; 4]);
            assert_eq!(o[9], first);
            assert_eq!(o[11], !first);
        }
    }

    #[test]
    fn best_runs_ratio_and_failures() {
        let trials = vec![
            TimedTrial::done(true, 20.0),
            TimedTrial::done(true, 16.0),
            TimedTrial::failed(true, "knocked off"),
            TimedTrial::done(false, 14.0),
            TimedTrial::done(false, 12.0),
            TimedTrial::failed(false, "timeout"),
            TimedTrial::failed(false, "timeout"),
        ];
        let s = SubjectRuns::new(0, true, trials);
        assert_eq!(s.best_on_s, Some(16.0));
        assert_eq!(s.best_off_s, Some(12.0));
        assert_eq!(s.ratio, Some(0.75));
        assert_eq!((s.failures(true), s.failures(false)), (1, 2));
        let none = SubjectRuns::new(1, false, vec![TimedTrial::failed(true, "x"), TimedTrial::done(false, 3.0)]);
        assert_eq!(none.ratio, None);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let sum = summarise(&[s, none], &mut rng);
        assert_eq!((sum.subjects, sum.with_ratio), (2, 1));
        assert_eq!(sum.mean_ratio, Some(0.75));
        assert_eq!((sum.failures_on, sum.trials_on, sum.failures_off, sum.trials_off), (2, 4, 2, 5));
        assert_eq!(sum.first_trial_on_s, Some(20.0));
        assert_eq!(sum.first_trial_off_s, None);
    }

    /// The interval of a known sample: the mean of 0..100 has a standard error of
    /// 29.0/√100, so the interval is about 49.5 ± 5.7; it holds the mean and narrows
    /// with the sample's spread.
    #[test]
    fn bootstrap_interval_of_a_known_sample() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let v: Vec<f64> = (0..100).map(f64::from).collect();
        let [lo, hi] = bootstrap_mean_ci(&v, &mut rng).unwrap();
        assert!(lo < 49.5 && hi > 49.5);
        assert!(((hi - lo) / 2.0 - 1.96 * 29.01 / 10.0).abs() < 0.8, "{lo} {hi}");
        let flat = vec![2.0; 10];
        assert_eq!(bootstrap_mean_ci(&flat, &mut rng), Some([2.0, 2.0]));
        assert_eq!(bootstrap_mean_ci(&[], &mut rng), None);
    }

    /// All failures without feedback and none with it: no resample has fewer.
    #[test]
    fn failure_alpha_of_one_sided_data() {
        let subj =
            |k| SubjectRuns::new(k, true, vec![TimedTrial::done(true, 1.0), TimedTrial::failed(false, "knocked off")]);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let s = summarise(&[subj(0), subj(1), subj(2)], &mut rng);
        assert_eq!(s.failure_alpha, 0.0);
    }
}
