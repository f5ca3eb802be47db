//! The simulated glove wearer: a true hand drawn within the biological ranges of the
//! thesis, and a CyberGlove sensor model with the imperfections the thesis reports.
//!
//! - [`draw_true_profile`]: bone lengths scaled by one common factor and per bone (the
//!   relative bone lengths vary little between people, Sec. 4.2.1.1), offsets, gains,
//!   the thumb's cross gains (Sec. 4.2.1.2) and the middle and ring knuckle offsets
//!   (Sec. 4.2.2.1), each within a fraction of its well radius ρ (`docs/hand-model.md`,
//!   the parameter vector p and the well radii ρ).
//! - [`SensorModel`]: what the glove does to the true joint angles: the linear sensor
//!   model of the true profile inverted (so the cross-coupling of the thumb sensors is the
//!   true profile's), a saturating thumb TR sensor (Sec. 4.2.2.4, 6.4.2), Gaussian noise,
//!   and quantisation at 0.2°–0.85° per step (Sec. 5.1.1, 4.2.1.4).
//! - [`Deformation`]: soft fingertips, which let the measured tips of a pinch pass each
//!   other by about 2 mm RMS, 3 mm peak (Sec. 4.2.1.4).
//!
//! [`Imperfections`] switches each effect; [`Imperfections::none`] gives noise-free
//! records that the true profile reproduces to rounding.

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use waldo_hand::{
    sensors_from_joints, thumb_mctwist_of, GloveRecord, HandJoints, HandProfile, ParamId, ParamKind, Sensor,
    SENSOR_COUNT,
};

use crate::error::GloveError;

/// How the true hand is drawn around the defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileDraw {
    /// Range of the common length factor applied to every bone and knuckle offset.
    pub scale: (f64, f64),
    /// Each bone's own factor is 1 ± this (uniform).
    pub per_bone: f64,
    /// Offsets, gains, cross gains and base_z deviate from the defaults by up to this
    /// fraction of their well radius ρ (uniform).
    pub rho_fraction: f64,
}

impl Default for ProfileDraw {
    fn default() -> Self {
        ProfileDraw { scale: (0.85, 1.15), per_bone: 0.05, rho_fraction: 0.5 }
    }
}

/// The thumb posture (TR, ABD) at which a drawn hand's MCtwist stays near the default's.
pub const TWIST_REFERENCE: (f64, f64) = (1.0, 0.5);

/// Draw a true hand profile. Deterministic in the generator's state.
///
/// Lengths: default × common factor × (1 ± per_bone). base_z: default × common factor
/// (a smaller hand is also narrower) ± rho_fraction·ρ. Offsets, gains and the TR/ABD
/// cross gains: default ± rho_fraction·ρ. The index's base_z stays 0 (by definition).
///
/// The MCtwist cross gains set the thumb's pronation (Sec. 4.1: for a given flexion and
/// abduction the thumb has a unique pronation), so they are drawn within half that range
/// (± rho_fraction·ρ/2), and the MCtwist offset is then chosen so that the twist at the
/// working posture [`TWIST_REFERENCE`] is the default's ± rho_fraction·ρ/2: raw sensor
/// values have no natural zero, and an offset drawn independently would turn the pad of
/// some thumbs away from the fingers.
pub fn draw_true_profile(draw: &ProfileDraw, rng: &mut ChaCha8Rng) -> HandProfile {
    let base = HandProfile::default();
    let mut p = base;
    let s = rng.gen_range(draw.scale.0..=draw.scale.1);
    const MCTWIST_ABD: usize = 15;
    const MCTWIST_TR: usize = 16;
    for id in ParamId::all() {
        let d = base.param(id);
        let u: f64 = rng.gen_range(-1.0..=1.0);
        let v = match id.kind() {
            ParamKind::Length => d * s * (1.0 + draw.per_bone * u),
            ParamKind::BaseZ if id.is_definitional() => 0.0,
            ParamKind::BaseZ => d * s + draw.rho_fraction * id.rho() * u,
            ParamKind::CrossGain if id.0 == MCTWIST_ABD || id.0 == MCTWIST_TR => {
                d + 0.5 * draw.rho_fraction * id.rho() * u
            }
            _ => d + draw.rho_fraction * id.rho() * u,
        };
        p.set_param(id, v);
    }
    // The twist at the working posture: default ± half the fraction of its ρ.
    let u: f64 = rng.gen_range(-1.0..=1.0);
    let (tr, abd) = TWIST_REFERENCE;
    let want = base.thumb.offset.mctwist + 0.5 * draw.rho_fraction * ParamId::thumb(4).rho() * u;
    p.thumb.offset.mctwist = 0.0;
    let model = waldo_hand::HandModel::new(p);
    if let Some((tw0, _, _)) = thumb_mctwist_of(model.profile(), tr, abd) {
        p.thumb.offset.mctwist = want - tw0;
    } else {
        p.thumb.offset.mctwist = base.thumb.offset.mctwist;
    }
    p
}

/// Which of the glove's imperfections the simulation applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Imperfections {
    /// Gaussian sensor noise.
    pub noise: bool,
    /// Quantisation of every sensor to its resolution.
    pub quantisation: bool,
    /// The saturating thumb TR sensor.
    pub tr_nonlinear: bool,
    /// Soft fingertips in pinches and rod tests.
    pub deformation: bool,
}

impl Imperfections {
    /// Every imperfection on (the default).
    pub fn all() -> Self {
        Imperfections { noise: true, quantisation: true, tr_nonlinear: true, deformation: true }
    }
    /// Noise-free: the records are the true profile's exact sensor values.
    pub fn none() -> Self {
        Imperfections { noise: false, quantisation: false, tr_nonlinear: false, deformation: false }
    }
}

impl Default for Imperfections {
    fn default() -> Self {
        Self::all()
    }
}

/// Resolution of each sensor as a joint angle under the default gains (degrees): the
/// thesis's 0.2°–0.8° by range of motion (Sec. 5.1.1), ±0.85° for the index MPJ
/// (Sec. 4.2.1.4). Small-range joints (abductions) resolve finer.
pub const RESOLUTION_DEG: [f64; SENSOR_COUNT] = [
    0.6, 0.4, 0.5, 0.4, // thumb rotation, mpj, ij, abduction
    0.85, 0.6, 0.4, // index
    0.85, 0.6, 0.4, 0.2, // middle, middle-index abduction
    0.85, 0.6, 0.4, 0.2, // ring, ring-middle abduction
    0.85, 0.6, 0.4, 0.2, // pinky, pinky-ring abduction
    0.5, 0.5, 0.5, // palm arch, wrist pitch, wrist yaw
];

/// The glove's sensor model.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    /// Quantisation step of each raw sensor (raw units).
    pub step: [f64; SENSOR_COUNT],
    /// Standard deviation of each sensor's noise (raw units), applied before quantisation.
    pub noise_sd: [f64; SENSOR_COUNT],
    /// The TR sensor saturates: raw = c + w·tanh((s − c)/w) for the linear-model value s
    /// (Sec. 4.2.2.4: "not linear across its range ... tends to calibrate to a higher
    /// gain"). This is w (raw units); the slope is 1 at c, so the true gain holds there.
    pub tr_saturation: f64,
    /// c: the raw TR value at which the sensor is exactly linear.
    pub tr_centre: f64,
    /// The palm arch and wrist sensors, which the hand model does not use.
    pub unused: [f64; 3],
}

impl SensorModel {
    /// The default glove for a wearer with this true profile: steps from
    /// [`RESOLUTION_DEG`] under the default gains, noise of half a step, the TR sensor
    /// linear at a TR angle of 0.8 rad with w = 2.
    pub fn for_profile(p: &HandProfile) -> Self {
        let d = HandProfile::default();
        let default_gain = |s: Sensor| -> f64 {
            use Sensor::*;
            match s {
                ThumbRotation => d.thumb.gain.tr,
                ThumbMpj => d.thumb.gain.mpj,
                ThumbIj => d.thumb.gain.ij,
                ThumbIndexAbduction => d.thumb.gain.abd,
                IndexMpj | MiddleMpj | RingMpj | PinkyMpj => d.index.gain.mpj,
                IndexPij | MiddlePij | RingPij | PinkyPij => d.index.gain.pij,
                IndexDij | MiddleDij | RingDij | PinkyDij => d.index.gain.dij,
                MiddleIndexAbduction | RingMiddleAbduction | PinkyRingAbduction => d.index.gain.abd,
                PalmArch | WristPitch | WristYaw => 1.0,
            }
        };
        let mut step = [0.0; SENSOR_COUNT];
        for (k, s) in Sensor::ALL.iter().enumerate() {
            step[k] = RESOLUTION_DEG[k].to_radians() / default_gain(*s);
        }
        let noise_sd = step.map(|q| 0.5 * q);
        let tr_centre = (0.8 - p.thumb.offset.tr) / p.thumb.gain.tr;
        SensorModel { step, noise_sd, tr_saturation: 2.0, tr_centre, unused: [0.2, 0.0, 0.0] }
    }
}

/// Soft fingertips: how far the measured tips of a pinch pass each other (Sec. 4.2.1.4).
/// A compression along the pinch plus a shear across it; the defaults give ≈ 2 mm RMS
/// and ≈ 3 mm peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deformation {
    /// Mean and standard deviation of the compression (mm), clipped to [0, max].
    pub compression_mean: f64,
    pub compression_sd: f64,
    pub compression_max: f64,
    /// Standard deviation of each shear component (mm), the shear clipped to `shear_max`.
    pub shear_sd: f64,
    pub shear_max: f64,
}

impl Default for Deformation {
    fn default() -> Self {
        Deformation { compression_mean: 1.4, compression_sd: 0.5, compression_max: 2.8, shear_sd: 0.9, shear_max: 2.0 }
    }
}

impl Deformation {
    /// Draw one deformation: (compression along the pinch, shear vector ⊥ `along`).
    pub fn draw(&self, along: &Vector3<f64>, rng: &mut ChaCha8Rng) -> (f64, Vector3<f64>) {
        let g = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
        let c = (self.compression_mean + self.compression_sd * g(rng)).clamp(0.0, self.compression_max);
        let a = along.normalize();
        let helper = if a.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let e1 = a.cross(&helper).normalize();
        let e2 = a.cross(&e1);
        let mut shear = e1 * (self.shear_sd * g(rng)) + e2 * (self.shear_sd * g(rng));
        let n = shear.norm();
        if n > self.shear_max {
            shear *= self.shear_max / n;
        }
        (c, shear)
    }
}

/// The simulated person wearing the glove: the true hand and the glove's sensor model.
#[derive(Debug, Clone, PartialEq)]
pub struct Wearer {
    /// The true hand profile (what calibration should find).
    pub profile: HandProfile,
    pub sensors: SensorModel,
    pub deformation: Deformation,
    pub imperfections: Imperfections,
}

impl Wearer {
    /// A wearer with the given true profile, the default glove and all imperfections.
    pub fn new(profile: HandProfile) -> Self {
        Wearer {
            sensors: SensorModel::for_profile(&profile),
            profile,
            deformation: Deformation::default(),
            imperfections: Imperfections::all(),
        }
    }

    /// A wearer with a profile drawn by [`draw_true_profile`].
    pub fn draw(draw: &ProfileDraw, rng: &mut ChaCha8Rng) -> Self {
        Self::new(draw_true_profile(draw, rng))
    }

    /// The glove record of one true posture: the true profile's sensor values (Eq. 4-12
    /// inverted), then the TR saturation, noise and quantisation as switched on.
    pub fn record(&self, joints: &HandJoints, rng: &mut ChaCha8Rng) -> Result<GloveRecord, GloveError> {
        let mut s = sensors_from_joints(&self.profile, joints, self.sensors.unused)?;
        let imp = &self.imperfections;
        if imp.tr_nonlinear {
            let (c, w) = (self.sensors.tr_centre, self.sensors.tr_saturation);
            let v = s.get(Sensor::ThumbRotation);
            s.set(Sensor::ThumbRotation, c + w * ((v - c) / w).tanh());
        }
        for k in 0..SENSOR_COUNT {
            let mut v = s.0[k];
            if imp.noise {
                let g: f64 = StandardNormal.sample(rng);
                v += self.sensors.noise_sd[k] * g;
            }
            if imp.quantisation {
                let q = self.sensors.step[k];
                v = (v / q).round() * q;
            }
            if !v.is_finite() {
                return Err(GloveError::Simulation(format!("sensor {} is not finite", waldo_hand::SENSOR_NAMES[k])));
            }
            s.0[k] = v;
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use waldo_hand::joints_from_sensors;

    #[test]
    fn draws_stay_in_range_and_are_seeded() {
        let draw = ProfileDraw::default();
        let d = HandProfile::default();
        for seed in 0..20 {
            let p = draw_true_profile(&draw, &mut ChaCha8Rng::seed_from_u64(seed));
            assert_eq!(p, draw_true_profile(&draw, &mut ChaCha8Rng::seed_from_u64(seed)));
            p.validate().unwrap();
            let s = p.thumb.lengths[1] / d.thumb.lengths[1];
            assert!((0.85 * 0.95 - 1e-12..=1.15 * 1.05 + 1e-12).contains(&s));
            for id in ParamId::all() {
                let (v, v0) = (p.param(id), d.param(id));
                match id.kind() {
                    ParamKind::Length => assert!((v / v0 - 1.0).abs() <= 0.15 * 1.05 + 0.05 + 1e-12),
                    ParamKind::BaseZ => {}
                    // The MCtwist offset is set from the twist at the working posture.
                    _ if id == ParamId::thumb(4) => assert!((v - v0).abs() <= id.rho(), "{id}: {v} vs {v0}"),
                    _ => assert!((v - v0).abs() <= 0.5 * id.rho() + 1e-12, "{id}: {v} vs {v0}"),
                }
            }
            assert_eq!(p.index.base_z, 0.0);
            let (tr, abd) = TWIST_REFERENCE;
            let tw = waldo_hand::thumb_mctwist_of(&p, tr, abd).unwrap().0;
            assert!((tw - d.thumb.offset.mctwist).abs() <= 0.25 + 1e-12, "twist {tw}");
        }
    }

    #[test]
    fn noise_free_records_invert_exactly_and_quantisation_is_bounded() {
        let p = draw_true_profile(&ProfileDraw::default(), &mut ChaCha8Rng::seed_from_u64(3));
        let mut w = Wearer::new(p);
        w.imperfections = Imperfections::none();
        let mut j = HandJoints {
            thumb: waldo_hand::ThumbJoints { tr: 0.9, abd: 0.5, mctwist: 0.0, mpj: 0.3, ij: 0.4 },
            ..Default::default()
        };
        j.fingers[0] = waldo_hand::FingerJoints { abd: 0.05, mpj: 0.7, pij: 0.9, dij: 0.6 };
        let rng = &mut ChaCha8Rng::seed_from_u64(1);
        let back = joints_from_sensors(&p, &w.record(&j, rng).unwrap());
        assert!((back.thumb.tr - 0.9).abs() < 1e-12 && (back.fingers[0].pij - 0.9).abs() < 1e-12);
        w.imperfections = Imperfections { quantisation: true, ..Imperfections::none() };
        let r = w.record(&j, rng).unwrap();
        for k in 0..SENSOR_COUNT {
            let q = w.sensors.step[k];
            assert!(((r.0[k] / q).round() * q - r.0[k]).abs() < 1e-12);
            let deg = q.to_degrees();
            assert!((0.2 / 1.0 - 1e-9..=0.85 / 0.7 + 1e-9).contains(&deg), "{k}: {deg}");
        }
    }
}
