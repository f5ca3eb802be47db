//! The simulated glove wearer: a true hand drawn within the biological ranges of the
//! thesis, and a CyberGlove sensor model with the imperfections the thesis reports and
//! those of a real glove that no linear model describes (`docs/wearer.md`).
//!
//! - [`draw_true_profile`]: bone lengths scaled by one common factor and per bone (the
//!   relative bone lengths vary little between people, Sec. 4.2.1.1), offsets, gains,
//!   the thumb's cross gains (Sec. 4.2.1.2) and the middle and ring knuckle offsets
//!   (Sec. 4.2.2.1), each within a fraction of its well radius ρ (the section "The parameter
//!   vector p and the well radii ρ" of this repository's `docs/hand.md`).
//! - [`SensorModel`]: what the glove does to the true joint angles: the linear sensor
//!   model of the true profile inverted (so the cross-coupling of the thumb sensors is the
//!   true profile's), a saturating thumb TR sensor (Sec. 4.2.2.4, 6.4.2), Gaussian noise,
//!   and quantisation at 0.2°–0.85° per step (Sec. 5.1.1, 4.2.1.4); for the realistic
//!   wearer ([`SensorModel::draw`]) also abduction–flexion coupling and a non-linearity
//!   per sensor, and the sizes of the effects that need a session's time
//!   ([`crate::glove::GloveSession`]: hysteresis, drift, re-seating, tremor).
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
    sensors_from_joints, thumb_mctwist_of, FingerJoints, GloveRecord, HandJoints, HandProfile, ParamId, ParamKind,
    Sensor, ThumbJoints, SENSOR_COUNT,
};

use crate::error::GloveError;
use crate::true_hand::HandQuirks;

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

/// Which of the wearer's imperfections the simulation applies.
///
/// The first four are the glove of the ideal wearer ([`Imperfections::ideal`]): a
/// linear sensor model that the calibration's own model matches, with noise,
/// quantisation, the saturating TR sensor and soft fingertips. The rest make the glove
/// and the person differ from any model waldo fits (each sized in [`SensorModel`] and
/// [`crate::glove::GloveSession`]): the realistic wearer has all of them
/// ([`Imperfections::all`], the default).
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
    /// Abduction sensors that read part of the flexion of the knuckles beside them.
    pub coupling: bool,
    /// A smooth (quadratic) non-linearity of every sensor about the middle of its range.
    pub nonlinearity: bool,
    /// Hysteresis of every sensor (a play of ±0.5–1°).
    pub hysteresis: bool,
    /// Slow drift of every sensor as the glove warms up (1–2° in the first 30 s of a
    /// session, settling).
    pub drift: bool,
    /// The glove taken off and put on again between sessions: every sensor shifted.
    pub reseat: bool,
    /// Physiological tremor (8–12 Hz) of every joint.
    pub tremor: bool,
    /// A grip squeeze that varies over a grasp and from one grasp to the next.
    pub squeeze_variation: bool,
    /// Each finger's own DIJ/PIJ ratio in the demonstrations, not the model's 2/3
    /// (0.6–0.75 per finger, ±0.05 from one grasp to the next; [`crate::true_hand`]).
    pub dij_ratio: bool,
    /// The thumb's unsensed MCtwist bent away from the sensor model's linear law.
    pub thumb_twist: bool,
    /// The little finger's abduction moving partly on its own (±3–5°), unseen by the glove.
    pub pinky_abduction: bool,
}

impl Imperfections {
    /// Every imperfection on: the realistic wearer (the default).
    pub fn all() -> Self {
        Imperfections {
            noise: true,
            quantisation: true,
            tr_nonlinear: true,
            deformation: true,
            coupling: true,
            nonlinearity: true,
            hysteresis: true,
            drift: true,
            reseat: true,
            tremor: true,
            squeeze_variation: true,
            dij_ratio: true,
            thumb_twist: true,
            pinky_abduction: true,
        }
    }
    /// The ideal wearer: a glove that the calibration's linear sensor model describes,
    /// with noise, quantisation, the saturating TR sensor and soft fingertips.
    pub fn ideal() -> Self {
        Imperfections { noise: true, quantisation: true, tr_nonlinear: true, deformation: true, ..Self::none() }
    }
    /// Noise-free: the records are the true profile's exact sensor values.
    pub fn none() -> Self {
        Imperfections {
            noise: false,
            quantisation: false,
            tr_nonlinear: false,
            deformation: false,
            coupling: false,
            nonlinearity: false,
            hysteresis: false,
            drift: false,
            reseat: false,
            tremor: false,
            squeeze_variation: false,
            dij_ratio: false,
            thumb_twist: false,
            pinky_abduction: false,
        }
    }
    /// The imperfections by name, as `--without` takes them.
    pub const NAMES: [&'static str; 14] = [
        "noise",
        "quantisation",
        "tr-saturation",
        "soft-tips",
        "coupling",
        "nonlinearity",
        "hysteresis",
        "drift",
        "reseat",
        "tremor",
        "squeeze-variation",
        "dij-ratio",
        "thumb-twist",
        "pinky-abduction",
    ];
    /// The switch of the imperfection called `name` (one of [`Self::NAMES`]).
    pub fn switch(&mut self, name: &str) -> Option<&mut bool> {
        Some(match name {
            "noise" => &mut self.noise,
            "quantisation" => &mut self.quantisation,
            "tr-saturation" => &mut self.tr_nonlinear,
            "soft-tips" => &mut self.deformation,
            "coupling" => &mut self.coupling,
            "nonlinearity" => &mut self.nonlinearity,
            "hysteresis" => &mut self.hysteresis,
            "drift" => &mut self.drift,
            "reseat" => &mut self.reseat,
            "tremor" => &mut self.tremor,
            "squeeze-variation" => &mut self.squeeze_variation,
            "dij-ratio" => &mut self.dij_ratio,
            "thumb-twist" => &mut self.thumb_twist,
            "pinky-abduction" => &mut self.pinky_abduction,
            _ => return None,
        })
    }
    /// The names of the imperfections switched on.
    pub fn on(&self) -> Vec<&'static str> {
        let mut c = *self;
        Self::NAMES.iter().copied().filter(|n| *c.switch(n).expect("a known name")).collect()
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
///
/// Raw values are the true profile's linear sensor model inverted (Eq. 4-12, so the
/// thumb's cross-coupled sensors are the true profile's), then, as switched on in
/// [`Imperfections`]: the abduction sensors' coupling to the flexion beside them, a
/// quadratic non-linearity per sensor, the TR sensor's saturation, noise and
/// quantisation. The effects that need time (hysteresis, drift, re-seating, tremor)
/// are a session's ([`crate::glove::GloveSession`]), sized here. Angles here are
/// joint angles; a sensor's raw change for an angle is the angle over its [`Self::gain`].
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
    /// Each sensor's joint angle per raw unit under the true profile (its own gain; 1
    /// for the unused sensors).
    pub gain: [f64; SENSOR_COUNT],
    /// Each sensor's raw value at the middle of its joint's range ([`MID_RANGE`]).
    pub centre: [f64; SENSOR_COUNT],
    /// The abduction sensors (thumb–index, middle–index, ring–middle, pinky–ring) read
    /// this share of the mean flexion (MPJ) of the knuckles beside them, as a joint
    /// angle: the sensor spans the gap between two knuckles, which opens as they flex.
    pub coupling: [f64; 4],
    /// Each sensor reads its joint angle a as a + β·(a − a_mid)² (β in 1/rad): a smooth
    /// non-linearity that a linear calibration takes up only in part.
    pub nonlinearity: [f64; SENSOR_COUNT],
    /// Each sensor's hysteresis: the half-width of its play (raw units).
    pub hysteresis: [f64; SENSOR_COUNT],
    /// The drift of a session: each sensor settles by a (signed) amount drawn in this
    /// range of degrees, exponentially with [`Self::drift_tau_s`].
    pub drift_deg: (f64, f64),
    /// Time constant of the drift (s): 1 − e^(−30/τ) of the amount in the first 30 s.
    pub drift_tau_s: f64,
    /// The shift of every sensor (degrees, signed, drawn in this range) each time the
    /// glove is put on again: every session after the first.
    pub reseat_deg: (f64, f64),
    /// Physiological tremor: amplitude (degrees) and frequency range (Hz) of every joint.
    pub tremor_deg: f64,
    pub tremor_hz: (f64, f64),
}

/// The sensors that the hand model reads: all but the palm arch and the wrist, the last
/// three.
pub(crate) const USED: usize = SENSOR_COUNT - 3;

/// The joint angles (rad) about which [`SensorModel::nonlinearity`] bends each sensor:
/// the middle of each joint's working range.
pub const MID_RANGE: HandJoints = HandJoints {
    thumb: ThumbJoints { tr: 0.8, abd: 0.3, mctwist: 0.0, mpj: 0.4, ij: 0.5 },
    fingers: [FingerJoints { abd: 0.0, mpj: 0.6, pij: 0.8, dij: 0.5 }; 4],
};

/// The knuckles beside each abduction sensor of [`SensorModel::coupling`]: the sensor
/// and the fingers (index 0 = index … 3 = pinky) whose MPJ flexion it reads.
pub const COUPLED: [(Sensor, [usize; 2]); 4] = [
    (Sensor::ThumbIndexAbduction, [0, 0]),
    (Sensor::MiddleIndexAbduction, [0, 1]),
    (Sensor::RingMiddleAbduction, [1, 2]),
    (Sensor::PinkyRingAbduction, [2, 3]),
];

/// The magnitude ranges the per-sensor effects of a drawn glove are drawn in (signs at
/// random where an effect has one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GloveDraw {
    /// Abduction–flexion coupling (share).
    pub coupling: (f64, f64),
    /// |β| of the non-linearity (1/rad).
    pub nonlinearity: (f64, f64),
    /// Hysteresis half-width (degrees).
    pub hysteresis_deg: (f64, f64),
    /// The TR sensor's saturation w as a joint angle (rad): at 0.8 rad either side of
    /// its linear point the sensed angle falls short by 0.8 − w·tanh(0.8/w) (0.10 rad
    /// for w = 1.2; the ideal wearer's w = 2 gives 0.02).
    pub tr_saturation_rad: f64,
}

impl Default for GloveDraw {
    fn default() -> Self {
        GloveDraw {
            coupling: (0.05, 0.15),
            nonlinearity: (0.05, 0.15),
            hysteresis_deg: (0.5, 1.0),
            tr_saturation_rad: 1.2,
        }
    }
}

impl SensorModel {
    /// The default glove for a wearer with this true profile (the ideal wearer's): steps
    /// from [`RESOLUTION_DEG`] under the default gains, noise of half a step, the TR
    /// sensor linear at a TR angle of 0.8 rad with w = 2, and the mid-points of the other effects' ranges
    /// ([`GloveDraw`]: 10 % coupling, β = +0.1/rad, ±0.75° play), drift of 2–4° with
    /// τ = 60 s, re-seating by 1–3°, tremor of 0.1° at 8–12 Hz.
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
        let gain = waldo_hand::sensor_gains(p);
        let unused = [0.2, 0.0, 0.0];
        let centre = sensors_from_joints(p, &MID_RANGE, unused).map(|s| s.0).unwrap_or([0.0; SENSOR_COUNT]);
        let g = GloveDraw::default();
        let mid = |r: (f64, f64)| 0.5 * (r.0 + r.1);
        let hysteresis = std::array::from_fn(|k| mid(g.hysteresis_deg).to_radians() / gain[k]);
        SensorModel {
            step,
            noise_sd,
            tr_saturation: 2.0,
            tr_centre,
            unused,
            gain,
            centre,
            coupling: [mid(g.coupling); 4],
            nonlinearity: [mid(g.nonlinearity); SENSOR_COUNT],
            hysteresis,
            drift_deg: (2.0, 4.0),
            drift_tau_s: 60.0,
            reseat_deg: (1.0, 3.0),
            tremor_deg: 0.1,
            tremor_hz: (8.0, 12.0),
        }
    }

    /// A glove drawn for this true profile (the realistic wearer's): [`Self::for_profile`]
    /// with each sensor's coupling, non-linearity (and its sign) and hysteresis drawn in
    /// `draw`'s ranges, and its TR saturation.
    pub fn draw(p: &HandProfile, draw: &GloveDraw, rng: &mut ChaCha8Rng) -> Self {
        let mut m = Self::for_profile(p);
        m.tr_saturation = draw.tr_saturation_rad / p.thumb.gain.tr.abs().max(1e-9);
        let mut u = |r: (f64, f64)| rng.gen_range(r.0..=r.1);
        for c in m.coupling.iter_mut() {
            *c = u(draw.coupling);
        }
        for k in 0..SENSOR_COUNT {
            let sign = if u((0.0, 1.0)) < 0.5 { -1.0 } else { 1.0 };
            m.nonlinearity[k] = sign * u(draw.nonlinearity);
            m.hysteresis[k] = u(draw.hysteresis_deg).to_radians() / m.gain[k];
        }
        m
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
    /// The person's own flat hand on a table (`crate::flat`): repeatable, not zero.
    pub flat: HandJoints,
    /// Where the person's hand departs from the model's kinematics (the model's own hand
    /// unless drawn: [`crate::true_hand::draw_quirks`]); [`Self::quirks`] applies the switches.
    pub hand: HandQuirks,
}

impl Wearer {
    /// A wearer with the given true profile, the default glove and all imperfections.
    pub fn new(profile: HandProfile) -> Self {
        Wearer {
            sensors: SensorModel::for_profile(&profile),
            profile,
            deformation: Deformation::default(),
            imperfections: Imperfections::all(),
            flat: crate::flat::FLAT,
            hand: HandQuirks::model(),
        }
    }

    /// The hand's departures from the model as switched on in [`Self::imperfections`].
    pub fn quirks(&self) -> HandQuirks {
        self.hand.switched(&self.imperfections)
    }

    /// A wearer with a profile drawn by [`draw_true_profile`].
    pub fn draw(draw: &ProfileDraw, rng: &mut ChaCha8Rng) -> Self {
        Self::new(draw_true_profile(draw, rng))
    }

    /// The glove record of one true posture, without the effects that need a session's
    /// time (hysteresis, drift, re-seating, tremor: [`crate::glove::GloveSession`]):
    /// [`Self::sensed`], then noise and quantisation as switched on.
    pub fn record(&self, joints: &HandJoints, rng: &mut ChaCha8Rng) -> Result<GloveRecord, GloveError> {
        let s = self.sensed(joints)?;
        self.digitise(s, rng)
    }

    /// The raw values of one true posture before noise: the true profile's sensor
    /// values (Eq. 4-12 inverted), then the abduction coupling, each sensor's
    /// non-linearity and the TR saturation as switched on. Deterministic.
    pub fn sensed(&self, joints: &HandJoints) -> Result<GloveRecord, GloveError> {
        let mut s = sensors_from_joints(&self.profile, joints, self.sensors.unused)?;
        let (imp, m) = (&self.imperfections, &self.sensors);
        if imp.coupling {
            for (k, (sensor, [a, b])) in COUPLED.iter().enumerate() {
                let flex = 0.5 * (joints.fingers[*a].mpj + joints.fingers[*b].mpj);
                let i = *sensor as usize;
                s.0[i] += m.coupling[k] * flex / m.gain[i];
            }
        }
        if imp.nonlinearity {
            for k in 0..USED {
                // a + β(a − a_mid)² as a joint angle, in raw units: s + β·g·(s − c)².
                let d = s.0[k] - m.centre[k];
                s.0[k] += m.nonlinearity[k] * m.gain[k] * d * d;
            }
        }
        if imp.tr_nonlinear {
            let (c, w) = (m.tr_centre, m.tr_saturation);
            let v = s.get(Sensor::ThumbRotation);
            s.set(Sensor::ThumbRotation, c + w * ((v - c) / w).tanh());
        }
        Ok(s)
    }

    /// Noise and quantisation of raw values as switched on; every value checked finite.
    pub fn digitise(&self, mut s: GloveRecord, rng: &mut ChaCha8Rng) -> Result<GloveRecord, GloveError> {
        let imp = &self.imperfections;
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

    #[test]
    fn a_drawn_glove_is_within_its_documented_ranges() {
        let p = draw_true_profile(&ProfileDraw::default(), &mut ChaCha8Rng::seed_from_u64(6));
        let d = GloveDraw::default();
        let m = SensorModel::draw(&p, &d, &mut ChaCha8Rng::seed_from_u64(2));
        assert_eq!(m, SensorModel::draw(&p, &d, &mut ChaCha8Rng::seed_from_u64(2)), "seeded");
        for c in m.coupling {
            assert!((d.coupling.0..=d.coupling.1).contains(&c), "{c}");
        }
        let (mut pos, mut neg) = (0, 0);
        for k in 0..SENSOR_COUNT {
            let b = m.nonlinearity[k];
            assert!((d.nonlinearity.0..=d.nonlinearity.1).contains(&b.abs()), "{k}: {b}");
            if b > 0.0 {
                pos += 1;
            } else {
                neg += 1;
            }
            let h = (m.hysteresis[k] * m.gain[k]).to_degrees();
            assert!((d.hysteresis_deg.0 - 1e-9..=d.hysteresis_deg.1 + 1e-9).contains(&h), "{k}: {h}°");
        }
        assert!(pos > 0 && neg > 0, "both signs of non-linearity");
        // TR: the sensed angle falls short by 0.8 − w·tanh(0.8/w) at 0.8 rad from its centre.
        let w = m.tr_saturation * p.thumb.gain.tr.abs();
        assert!((w - d.tr_saturation_rad).abs() < 1e-12);
        assert!(((0.8 - w * (0.8 / w).tanh()) - 0.0999).abs() < 0.002);
    }

    #[test]
    fn coupling_and_nonlinearity_read_as_documented() {
        let p = HandProfile::default();
        let mut w = Wearer::new(p);
        let mut j = MID_RANGE;
        j.fingers[0].mpj = 1.0;
        j.fingers[1].mpj = 0.4;
        w.imperfections = Imperfections::none();
        let lin = w.sensed(&j).unwrap();
        // Coupling alone: the middle–index abduction sensor reads κ × the mean MPJ of the
        // index and the middle, as a joint angle; the flexion sensors are untouched.
        w.imperfections = Imperfections { coupling: true, ..Imperfections::none() };
        let c = w.sensed(&j).unwrap();
        let k = Sensor::MiddleIndexAbduction as usize;
        let want = w.sensors.coupling[1] * 0.7;
        assert!(((c.0[k] - lin.0[k]) * w.sensors.gain[k] - want).abs() < 1e-12);
        assert_eq!(c.0[Sensor::IndexMpj as usize], lin.0[Sensor::IndexMpj as usize]);
        // The non-linearity alone: a + β(a − a_mid)² for the index MPJ.
        w.imperfections = Imperfections { nonlinearity: true, ..Imperfections::none() };
        let n = w.sensed(&j).unwrap();
        let k = Sensor::IndexMpj as usize;
        let beta = w.sensors.nonlinearity[k];
        let angle = (n.0[k] - lin.0[k]) * w.sensors.gain[k];
        assert!((angle - beta * (1.0f64 - MID_RANGE.fingers[0].mpj).powi(2)).abs() < 1e-12, "{angle}");
    }
}
