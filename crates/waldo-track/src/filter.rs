//! The commanded hand's input filter.
//!
//! A glove is noisy: 0.5° of joint noise is about 1 mm of fingertip jitter at 100 Hz.
//! Unfiltered, that jitter moves a held object, and a finger whose spring is near the
//! edge of its friction cone can be made to slide by it. The filter smooths the raw
//! glove record (all 22 sensors; the sensor → joint model is affine, so this is the
//! same as smoothing the joint angles) before the forward kinematics, so the commanded
//! hand stays a posture of the hand model.
//!
//! [`TipFilter::Critical`] is a critically damped second-order low-pass, two cascaded
//! exponential smoothers with the time constant τ each, exact for any time step
//! (α = 1 − e^{−Δt/τ}): transfer function 1/(τs + 1)², no overshoot on a step, and a
//! steady lag on a ramp of 2a/(1 − a)·Δt with a = e^{−Δt/τ} (→ 2τ as Δt → 0): 11.6 ms
//! for τ = 10 ms at 100 Hz, i.e. 0.23 mm at 20 mm/s. White noise keeps
//! 0.53 of its standard deviation at that setting (both measured by the tests below).
//! [`TipFilter::ZeroLag`] (the default) is Brown's double exponential smoothing: the same
//! two smoothers, put out as 2·s₁ − s₂, which follows a ramp with no steady lag at all
//! (the smoothers' lags cancel) and overshoots a step by e⁻² = 13.5 % at t = 2τ (the
//! contact decisions do not see it: they use the unfiltered record). With τ = 50 ms it
//! keeps 0.48 of white noise's standard deviation at 100 Hz (the critical filter at 10 ms:
//! 0.53), and on the simulated wearers it tracks the noise-free
//! demonstrations as if unfiltered (the pencil, rolled at up to 1.9 rad/s: 0.016 rad with
//! the critical filter's lag, 0.006 with this) with the noisy ones as well as or better
//! than the critical filter (over wearers 1–12 the sphere's mean rotation error 0.038
//! against 0.039 rad).
//! [`TipFilter::None`] passes the record through.

use waldo_hand::{GloveRecord, SENSOR_COUNT};

/// The commanded-hand filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TipFilter {
    /// Raw records (the thesis's behaviour).
    None,
    /// Critically damped second order with time constant `tau_s` (s) per pole.
    Critical { tau_s: f64 },
    /// Brown's double exponential smoothing with time constant `tau_s` (s): no lag on
    /// a ramp.
    ZeroLag { tau_s: f64 },
}

impl Default for TipFilter {
    /// Zero lag, τ = 50 ms: no ramp lag, 0.48 of the jitter.
    fn default() -> Self {
        TipFilter::ZeroLag { tau_s: 0.050 }
    }
}

impl TipFilter {
    /// The steady lag on a ramp sampled every `dt` seconds (s).
    pub fn ramp_lag_s(&self, dt: f64) -> f64 {
        match self {
            TipFilter::None => 0.0,
            TipFilter::Critical { tau_s } => {
                let a = (-dt / tau_s).exp();
                2.0 * a / (1.0 - a) * dt
            }
            TipFilter::ZeroLag { .. } => 0.0,
        }
    }
}

/// The filter's state: the two smoother stages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterState {
    stage1: [f64; SENSOR_COUNT],
    stage2: [f64; SENSOR_COUNT],
    primed: bool,
}

impl Default for FilterState {
    fn default() -> Self {
        FilterState { stage1: [0.0; SENSOR_COUNT], stage2: [0.0; SENSOR_COUNT], primed: false }
    }
}

impl FilterState {
    /// Forget the history: the next record passes through unchanged.
    pub fn reset(&mut self) {
        self.primed = false;
    }

    /// Filter one record taken `dt` seconds after the previous one. The first record
    /// after a reset initialises the state (no start-up transient).
    pub fn apply(&mut self, filter: &TipFilter, record: &GloveRecord, dt: f64) -> GloveRecord {
        match filter {
            TipFilter::None => *record,
            TipFilter::Critical { tau_s } | TipFilter::ZeroLag { tau_s } => {
                if !self.primed || !(*tau_s > 0.0) {
                    self.stage1 = record.0;
                    self.stage2 = record.0;
                    self.primed = true;
                    return *record;
                }
                let alpha = 1.0 - (-dt / tau_s).exp();
                for k in 0..SENSOR_COUNT {
                    self.stage1[k] += alpha * (record.0[k] - self.stage1[k]);
                    self.stage2[k] += alpha * (self.stage1[k] - self.stage2[k]);
                }
                if let TipFilter::ZeroLag { .. } = filter {
                    let mut out = self.stage2;
                    for k in 0..SENSOR_COUNT {
                        out[k] = 2.0 * self.stage1[k] - self.stage2[k];
                    }
                    return GloveRecord(out);
                }
                GloveRecord(self.stage2)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_lag_is_two_time_constants_and_steps_do_not_overshoot() {
        let f = TipFilter::Critical { tau_s: 0.010 };
        let dt = 0.01;
        let last = ramp_lag(&f, 400);
        // Discrete lag: 2·e^{−Δt/τ}/(1 − e^{−Δt/τ})·Δt = 11.6 ms at τ = Δt = 10 ms
        // (the continuous 2τ = 20 ms minus the sample-and-hold's advance).
        let expect = f.ramp_lag_s(dt);
        assert!((last - expect).abs() < 1e-9 && (expect - 0.01164).abs() < 1e-5, "lag {last} vs {expect}");
        let (peak, _) = step_peak(&f, 100);
        assert!(peak <= 1.0 && peak > 0.999);
    }

    /// The lag behind a ramp of 1 unit/s after `records` records at 100 Hz (s).
    fn ramp_lag(f: &TipFilter, records: usize) -> f64 {
        let mut s = FilterState::default();
        let mut lag = 0.0;
        for i in 0..records {
            let t = i as f64 * 0.01;
            let mut r = GloveRecord::default();
            r.0[3] = t;
            lag = t - s.apply(f, &r, 0.01).0[3];
        }
        lag
    }

    /// The peak and the last output over `records` records at 100 Hz of a unit step.
    fn step_peak(f: &TipFilter, records: usize) -> (f64, f64) {
        let mut s = FilterState::default();
        s.apply(f, &GloveRecord::default(), 0.01);
        let mut one = GloveRecord::default();
        one.0[0] = 1.0;
        let (mut peak, mut last) = (0.0f64, 0.0);
        for _ in 0..records {
            last = s.apply(f, &one, 0.01).0[0];
            peak = peak.max(last);
        }
        (peak, last)
    }

    /// The standard deviation the filter keeps of uniform white noise at 100 Hz.
    fn white_noise_kept(f: &TipFilter) -> f64 {
        let mut s = FilterState::default();
        let mut x = 0x9E3779B97F4A7C15u64;
        let (mut sum_in, mut sum_out) = (0.0, 0.0);
        for i in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let mut r = GloveRecord::default();
            r.0[0] = u;
            let y = s.apply(f, &r, 0.01).0[0];
            if i > 1000 {
                sum_in += u * u;
                sum_out += y * y;
            }
        }
        (sum_out / sum_in).sqrt()
    }

    #[test]
    fn white_noise_reduction() {
        let ratio = white_noise_kept(&TipFilter::Critical { tau_s: 0.010 });
        assert!((ratio - 0.53).abs() < 0.01, "{ratio}");
    }

    #[test]
    fn zero_lag_follows_a_ramp_exactly_and_overshoots_a_step_by_e_to_the_minus_two() {
        let f = TipFilter::default();
        assert_eq!(f, TipFilter::ZeroLag { tau_s: 0.050 });
        let dt = 0.01;
        let lag = ramp_lag(&f, 600);
        // The discrete smoothers' ramp lags are (1 − α)/α·Δt each: 2·s₁ − s₂ cancels them.
        assert!(lag.abs() < 1e-9, "lag {lag}");
        assert_eq!(f.ramp_lag_s(dt), 0.0);
        let (peak, _) = step_peak(&f, 200);
        // Continuous: 1 + e⁻² at t = 2τ; sampled at 100 Hz a little less.
        assert!(peak > 1.10 && peak < 1.0 + (-2.0f64).exp() + 1e-9, "peak {peak}");
        let (_, last) = step_peak(&f, 201);
        assert!((last - 1.0).abs() < 1e-6);
    }

    #[test]
    fn zero_lag_white_noise_reduction() {
        let ratio = white_noise_kept(&TipFilter::ZeroLag { tau_s: 0.050 });
        assert!((ratio - 0.476).abs() < 0.01, "{ratio}");
    }

    #[test]
    fn none_passes_through() {
        let mut s = FilterState::default();
        let mut r = GloveRecord::default();
        r.0[5] = 3.0;
        assert_eq!(s.apply(&TipFilter::None, &r, 0.01), r);
    }
}
