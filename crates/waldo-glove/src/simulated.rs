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
/// model (true profile, TR saturation, noise, quantisation), seeded, deterministic.
pub struct SimulatedSource {
    wearer: Wearer,
    motion: Motion,
    next: usize,
    rng: ChaCha8Rng,
    pacer: Pacer,
}

impl SimulatedSource {
    /// Stream `motion` through `wearer`'s glove; `seed` drives the sensor noise.
    pub fn new(wearer: Wearer, motion: Motion, seed: u64, pacing: Pacing) -> Self {
        SimulatedSource { wearer, motion, next: 0, rng: ChaCha8Rng::seed_from_u64(seed), pacer: Pacer::new(pacing) }
    }
}

impl GloveSource for SimulatedSource {
    fn next_record(&mut self) -> Result<Option<TimedRecord>, SourceError> {
        let Some(p) = self.motion.postures.get(self.next).copied() else { return Ok(None) };
        self.next += 1;
        let record = self
            .wearer
            .record(&p.joints, &mut self.rng)
            .map_err(|e| SourceError::Failed { source_name: self.name().into(), source: Box::new(e) })?;
        self.pacer.wait(p.t);
        Ok(Some(TimedRecord { t: Some(p.t), record, pair: p.pair, separation_mm: p.separation_mm }))
    }

    fn name(&self) -> &str {
        "simulated wearer"
    }
}
