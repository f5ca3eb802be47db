//! Scripted motions of the simulated wearer and the source that streams them.
//!
//! A [`Motion`] is what the person's hand does, record by record: the measured
//! (commanded) joint angles, before the glove's sensor model, with the calibration or
//! separation annotation of each row. [`SimulatedSource`] turns it into glove records
//! through a [`Wearer`]'s sensor model with its own seeded noise, one record per
//! `next_record`, paced like a replay.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use waldo_hand::{Finger, HandJoints};

use crate::glove::GloveSession;
use crate::source::{GloveSource, Pacer, Pacing, SourceError, TimedRecord};
use crate::wearer::Wearer;

/// One record's worth of the wearer's hand: what the glove measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture {
    /// Time (s).
    pub t: f64,
    /// The measured joint angles (the commanded hand of Sec. 6.2).
    pub joints: HandJoints,
    /// Calibration pinches: the finger touching the thumb.
    pub pair: Option<Finger>,
    /// Separation tests: the rod length between the thumb and the `pair` finger (mm).
    pub separation_mm: Option<f64>,
}

/// A scripted motion: postures at the glove's record times.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Motion {
    pub postures: Vec<Posture>,
}

/// The simulated wearer as a glove source: each posture of a motion through the sensor
/// model (true profile, its imperfections, noise, quantisation) in a session of the
/// glove ([`GloveSession`]), seeded, deterministic.
pub struct SimulatedSource {
    wearer: Wearer,
    motion: Motion,
    next: usize,
    rng: ChaCha8Rng,
    pacer: Pacer,
    session: GloveSession,
}

impl SimulatedSource {
    /// Stream `motion` through `wearer`'s glove in a first session of its own; `seed`
    /// drives the sensor noise and the session's draws.
    pub fn new(wearer: Wearer, motion: Motion, seed: u64, pacing: Pacing) -> Self {
        let mut draws = ChaCha8Rng::seed_from_u64(seed);
        draws.set_stream(1);
        let session = GloveSession::new(&wearer, 0, &mut draws);
        Self::in_session(wearer, session, motion, seed, pacing)
    }

    /// Stream `motion` as the next recording of `session` (its clock at the motion's
    /// t = 0); `seed` drives the sensor noise.
    pub fn in_session(wearer: Wearer, session: GloveSession, motion: Motion, seed: u64, pacing: Pacing) -> Self {
        SimulatedSource {
            wearer,
            motion,
            next: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            pacer: Pacer::new(pacing),
            session,
        }
    }

    /// The session, its clock moved past this recording's last record and `pause_s`.
    pub fn into_session(self, pause_s: f64) -> GloveSession {
        let mut s = self.session;
        let end = self.motion.postures.last().map_or(0.0, |p| p.t + 0.01);
        s.advance(end + pause_s);
        s
    }
}

impl GloveSource for SimulatedSource {
    fn next_record(&mut self) -> Result<Option<TimedRecord>, SourceError> {
        let Some(p) = self.motion.postures.get(self.next).copied() else { return Ok(None) };
        self.next += 1;
        let record = self
            .session
            .record(&self.wearer, &p.joints, p.t, &mut self.rng)
            .map_err(|e| SourceError::Failed { source_name: self.name().into(), source: Box::new(e) })?;
        self.pacer.wait(p.t);
        Ok(Some(TimedRecord { t: Some(p.t), record, pair: p.pair, separation_mm: p.separation_mm }))
    }

    fn name(&self) -> &str {
        "simulated wearer"
    }
}
