//! The glove over a session: the effects of the realistic wearer that need time.
//!
//! A session is one time the glove is worn, from putting it on to taking it off. Its
//! recordings follow each other on one clock. Over a session, as switched on in
//! [`Imperfections`] and sized in [`SensorModel`]:
//!
//! - **re-seating**: every session after the first shifts each sensor by a signed
//!   amount (1–3° as a joint angle): the glove sits a little differently each time;
//! - **drift**: each sensor settles by a signed 2–4° as the glove warms, with a time
//!   constant of 60 s (1 − e^(−t/τ): 0.8–1.6° in the first 30 s);
//! - **tremor**: every sensed joint shakes at a frequency of 8–12 Hz by 0.1°;
//! - **hysteresis**: each sensor's reading lags a reversal of its joint by a play of
//!   ±0.5–1° (a backlash: the reading follows only once the joint has moved the play's
//!   width the other way), its state carried from one recording of the session to the
//!   next;
//!
//! on top of [`Wearer::sensed`] (coupling, non-linearity, TR saturation) and before
//! [`Wearer::digitise`] (noise, quantisation). With none of them on, a session's record
//! is exactly [`Wearer::record`].

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use waldo_hand::{GloveRecord, HandJoints, SENSOR_COUNT};

use crate::error::GloveError;
use crate::wearer::{Imperfections, Wearer};

use crate::wearer::USED;

/// One session of the glove: its clock, re-seat shift, drift and hysteresis state.
#[derive(Debug, Clone, PartialEq)]
pub struct GloveSession {
    /// 0 for the first session (the calibration's), 1, 2 … after each re-seating.
    pub index: u32,
    /// Session time (s) at which the current recording's t = 0 falls.
    pub clock_s: f64,
    /// Each sensor's re-seat shift (raw units).
    pub seat: [f64; SENSOR_COUNT],
    /// Each sensor's drift when settled (raw units).
    pub drift: [f64; SENSOR_COUNT],
    tremor_hz: [f64; SENSOR_COUNT],
    tremor_phase: [f64; SENSOR_COUNT],
    /// The hysteresis play's output of each sensor, once it has a reading.
    play: [Option<f64>; SENSOR_COUNT],
}

impl GloveSession {
    /// Session `index` of `wearer`'s glove, its shifts and drift drawn from `rng`
    /// (deterministic in its state; drawn whether or not they are switched on, so that
    /// switching one off leaves the others' draws as they were).
    pub fn new(wearer: &Wearer, index: u32, rng: &mut ChaCha8Rng) -> Self {
        let m = &wearer.sensors;
        let mut signed = |r: (f64, f64), g: f64| -> f64 {
            let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
            sign * rng.gen_range(r.0..=r.1).to_radians() / g
        };
        let mut seat = [0.0; SENSOR_COUNT];
        let mut drift = [0.0; SENSOR_COUNT];
        for k in 0..USED {
            let s = signed(m.reseat_deg, m.gain[k]);
            if index > 0 {
                seat[k] = s;
            }
            drift[k] = signed(m.drift_deg, m.gain[k]);
        }
        let mut tremor_hz = [0.0; SENSOR_COUNT];
        let mut tremor_phase = [0.0; SENSOR_COUNT];
        for k in 0..USED {
            tremor_hz[k] = rng.gen_range(m.tremor_hz.0..=m.tremor_hz.1);
            tremor_phase[k] = rng.gen_range(0.0..std::f64::consts::TAU);
        }
        GloveSession { index, clock_s: 0.0, seat, drift, tremor_hz, tremor_phase, play: [None; SENSOR_COUNT] }
    }

    /// The next recording starts `seconds` after the current one's t = 0.
    pub fn advance(&mut self, seconds: f64) {
        if seconds.is_finite() && seconds > 0.0 {
            self.clock_s += seconds;
        }
    }

    /// The glove record of one true posture at the recording's time `t` (s).
    pub fn record(
        &mut self,
        wearer: &Wearer,
        joints: &HandJoints,
        t: f64,
        rng: &mut ChaCha8Rng,
    ) -> Result<GloveRecord, GloveError> {
        let mut s = wearer.sensed(joints)?;
        let (imp, m): (&Imperfections, _) = (&wearer.imperfections, &wearer.sensors);
        let now = self.clock_s + t;
        for k in 0..USED {
            let mut v = s.0[k];
            if imp.tremor {
                let a = m.tremor_deg.to_radians() / m.gain[k];
                v += a * (std::f64::consts::TAU * self.tremor_hz[k] * now + self.tremor_phase[k]).sin();
            }
            if imp.drift && m.drift_tau_s > 0.0 {
                v += self.drift[k] * (1.0 - (-now.max(0.0) / m.drift_tau_s).exp());
            }
            if imp.reseat {
                v += self.seat[k];
            }
            if imp.hysteresis {
                let h = m.hysteresis[k];
                // A play (backlash) of half-width h: the output moves only when the input
                // leaves the band [out − h, out + h].
                let out = match self.play[k] {
                    None => v,
                    Some(o) if v > o + h => v - h,
                    Some(o) if v < o - h => v + h,
                    Some(o) => o,
                };
                self.play[k] = Some(out);
                v = out;
            }
            s.0[k] = v;
        }
        wearer.digitise(s, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use waldo_hand::HandProfile;

    fn posture(mpj: f64) -> HandJoints {
        let mut j = crate::wearer::MID_RANGE;
        j.thumb.mctwist = 0.0;
        j.fingers[0].mpj = mpj;
        j
    }

    #[test]
    fn without_its_effects_a_session_is_the_static_record() {
        let mut w = Wearer::new(HandProfile::default());
        w.imperfections = Imperfections::ideal();
        let mut s = GloveSession::new(&w, 2, &mut ChaCha8Rng::seed_from_u64(1));
        s.advance(100.0);
        let j = posture(0.7);
        let a = s.record(&w, &j, 3.0, &mut ChaCha8Rng::seed_from_u64(5)).unwrap();
        let b = w.record(&j, &mut ChaCha8Rng::seed_from_u64(5)).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn hysteresis_is_a_play_of_its_width() {
        let mut w = Wearer::new(HandProfile::default());
        w.imperfections = Imperfections { hysteresis: true, ..Imperfections::none() };
        let k = waldo_hand::Sensor::IndexMpj as usize;
        let h = w.sensors.hysteresis[k];
        let mut s = GloveSession::new(&w, 0, &mut ChaCha8Rng::seed_from_u64(1));
        let rng = &mut ChaCha8Rng::seed_from_u64(2);
        let raw =
            |s: &mut GloveSession, mpj: f64, rng: &mut ChaCha8Rng| s.record(&w, &posture(mpj), 0.0, rng).unwrap().0[k];
        let lin = |mpj: f64| w.sensed(&posture(mpj)).unwrap().0[k];
        // Up from 0.2 to 1.0: the reading lags by h; back down by 0.5·h: it does not move.
        raw(&mut s, 0.2, rng);
        let up = raw(&mut s, 1.0, rng);
        assert!((up - (lin(1.0) - h)).abs() < 1e-12, "{up} vs {}", lin(1.0) - h);
        let g = w.sensors.gain[k];
        let back = raw(&mut s, 1.0 - 0.5 * h * g, rng);
        assert!((back - up).abs() < 1e-12);
        // Down to 0.2: it leads by h.
        let down = raw(&mut s, 0.2, rng);
        assert!((down - (lin(0.2) + h)).abs() < 1e-12);
        let deg = (h * g).to_degrees();
        assert!((0.5..=1.0).contains(&deg), "{deg}");
    }

    #[test]
    fn drift_settles_and_reseating_shifts_later_sessions_only() {
        let mut w = Wearer::new(HandProfile::default());
        w.imperfections = Imperfections { drift: true, reseat: true, ..Imperfections::none() };
        let rng = &mut ChaCha8Rng::seed_from_u64(9);
        let j = posture(0.5);
        let lin = w.sensed(&j).unwrap();
        let mut first = GloveSession::new(&w, 0, &mut ChaCha8Rng::seed_from_u64(3));
        assert_eq!(first.record(&w, &j, 0.0, rng).unwrap(), lin);
        let mut second = GloveSession::new(&w, 1, &mut ChaCha8Rng::seed_from_u64(3));
        let at0 = second.record(&w, &j, 0.0, rng).unwrap();
        second.advance(1e4);
        let late = second.record(&w, &j, 0.0, rng).unwrap();
        for k in 0..USED {
            let g = w.sensors.gain[k];
            let shift = ((at0.0[k] - lin.0[k]) * g).to_degrees().abs();
            assert!((1.0 - 1e-9..=3.0 + 1e-9).contains(&shift), "sensor {k}: shift {shift}°");
            let settled = ((late.0[k] - at0.0[k]) * g).to_degrees().abs();
            assert!((2.0 - 1e-6..=4.0 + 1e-6).contains(&settled), "sensor {k}: drift {settled}°");
        }
    }
}
