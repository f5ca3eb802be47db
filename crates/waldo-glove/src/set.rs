//! A complete simulated data set in a folder (`waldo simulate`): the true hand, the
//! calibration and separation recordings, and every demonstration with its scene and
//! true trajectory, with a README line per file. Seeded and deterministic: the same
//! options give the same bytes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use waldo_hand::{Finger, GloveRecording, HandModel, HandProfile};

use waldo_io::{layout, DemoFile, DemoFolder};

use crate::demo::{Demo, DemoOptions, SqueezeVariation};
use crate::error::GloveError;
use crate::flat::{flat_motion, FlatOptions};
use crate::glove::GloveSession;
use crate::pinch::{PinchOptions, PinchSet};
use crate::simulated::{Motion, SimulatedSource};
use crate::source::{record, Pacing};
use crate::true_hand::{draw_quirks, grasp_ratios, HandDraw, HandQuirks, PinkyWander};
use crate::wearer::{GloveDraw, Imperfections, ProfileDraw, SensorModel, Wearer};
use rand::Rng;

/// Options of a simulated data set.
///
/// A set is two sessions of the glove. The first, the calibration's: the pinches, the
/// rods, then the flat hand. The glove is then taken off and put on again (re-seated),
/// and the second session holds each demonstration after a flat hand, then a flat hand
/// and a rod test held out from the calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct SetOptions {
    pub seed: u64,
    /// The wearer's imperfections ([`Imperfections`]).
    pub imperfections: Imperfections,
    pub draw: ProfileDraw,
    /// The per-sensor effects of the glove drawn in these ranges (the realistic
    /// wearer); `None`: the default glove of [`SensorModel::for_profile`] (the ideal
    /// wearer's).
    pub glove: Option<GloveDraw>,
    pub pinch: PinchOptions,
    pub demo: DemoOptions,
    /// The flat hand.
    pub flat: FlatOptions,
    /// Poses per rod and finger of the held-out rod test.
    pub holdout_poses_per_rod: usize,
    /// With `squeeze_variation` on: each grasp's squeeze factor is drawn in this range,
    /// and it wanders by this relative amplitude while held.
    pub squeeze_factor: (f64, f64),
    pub squeeze_wander: f64,
    /// The pause between two recordings of a session (s).
    pub pause_s: f64,
    /// The person's hand departs from the model's kinematics within these ranges (the
    /// realistic wearer); `None`: the model's own hand (the ideal wearer's).
    pub hand: Option<HandDraw>,
}

impl SetOptions {
    /// The ideal wearer with this seed (a glove the calibration's linear model
    /// describes, [`Imperfections::ideal`]); `noise_free` switches every imperfection
    /// off.
    pub fn new(seed: u64, noise_free: bool) -> Self {
        // The ideal person lays the hand flat the same way every time.
        let flat = FlatOptions { repeat_deg: (0.0, 0.0), ..FlatOptions::default() };
        SetOptions {
            seed,
            imperfections: if noise_free { Imperfections::none() } else { Imperfections::ideal() },
            draw: ProfileDraw::default(),
            glove: None,
            pinch: PinchOptions::default(),
            demo: DemoOptions::default(),
            flat,
            holdout_poses_per_rod: 30,
            squeeze_factor: (0.8, 1.2),
            squeeze_wander: 0.15,
            pause_s: 5.0,
            hand: None,
        }
    }

    /// The realistic wearer with this seed: every imperfection of [`Imperfections::all`],
    /// the glove's per-sensor effects drawn ([`GloveDraw`]).
    pub fn realistic(seed: u64) -> Self {
        SetOptions {
            imperfections: Imperfections::all(),
            glove: Some(GloveDraw::default()),
            flat: FlatOptions::default(),
            hand: Some(HandDraw::default()),
            ..Self::new(seed, false)
        }
    }
}

impl SetOptions {
    /// The kind of wearer these options describe: no imperfection at all is the
    /// noise-free one, a drawn glove the realistic one, the default glove the ideal one
    /// (whatever single imperfections are switched off).
    pub fn wearer_kind(&self) -> WearerKind {
        if self.imperfections == Imperfections::none() {
            WearerKind::NoiseFree
        } else if self.glove.is_some() {
            WearerKind::Realistic
        } else {
            WearerKind::Ideal
        }
    }
}

/// Which simulated wearer (`--wearer`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WearerKind {
    /// Every imperfection ([`SetOptions::realistic`]): the default.
    #[default]
    Realistic,
    /// The glove that the calibration's linear model describes ([`Imperfections::ideal`]).
    Ideal,
    /// No imperfection at all.
    NoiseFree,
}

impl WearerKind {
    pub const NAMES: [&'static str; 3] = ["realistic", "ideal", "noise-free"];

    /// The kind called `name` (one of [`Self::NAMES`]).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "realistic" => Some(WearerKind::Realistic),
            "ideal" => Some(WearerKind::Ideal),
            "noise-free" => Some(WearerKind::NoiseFree),
            _ => None,
        }
    }

    /// [`parse`](Self::parse), or a one-line refusal listing the names.
    pub fn from_name(name: &str) -> Result<Self, String> {
        Self::parse(name).ok_or_else(|| format!("no wearer `{name}` (one of {})", Self::NAMES.join(", ")))
    }

    /// Its name, as `--wearer` takes it.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The set options of this wearer with `seed`, the imperfections named in
    /// `without` switched off (`waldo simulate --without`).
    pub fn options_without(self, seed: u64, without: &[String]) -> Result<SetOptions, String> {
        let mut opts = self.options(seed);
        for name in without {
            match opts.imperfections.switch(name.trim()) {
                Some(on) => *on = false,
                None => return Err(format!("no imperfection `{name}` (one of {})", Imperfections::NAMES.join(", "))),
            }
        }
        Ok(opts)
    }

    /// The set options of this wearer with `seed`.
    pub fn options(self, seed: u64) -> SetOptions {
        match self {
            WearerKind::Realistic => SetOptions::realistic(seed),
            WearerKind::Ideal => SetOptions::new(seed, false),
            WearerKind::NoiseFree => SetOptions::new(seed, true),
        }
    }
}

/// One file of the set.
#[derive(Debug, Clone, PartialEq)]
pub struct SetFile {
    pub name: String,
    /// The README line.
    pub about: String,
}

/// What was written.
#[derive(Debug, Clone)]
pub struct SetSummary {
    pub dir: PathBuf,
    pub files: Vec<SetFile>,
    /// The true profile.
    pub profile: HandProfile,
    /// RMS thumb–pair tip distance of the calibration recording under the true profile
    /// (mm): the data's floor.
    pub calibration_truth_rms_mm: f64,
    /// RMS of (tip distance − rod length) of the separation rows under the truth (mm).
    pub separation_truth_rms_mm: f64,
    /// The same of the held-out rod test.
    pub holdout_truth_rms_mm: f64,
    pub demos: Vec<Demo>,
}

/// Independent random streams of a set, one per purpose.
fn stream(seed: u64, k: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k);
    rng
}

/// The seed of the sensor noise of the k-th recording.
fn noise_seed(seed: u64, k: u64) -> u64 {
    seed ^ 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(k + 1)
}

/// The glove recording of a motion through the wearer's sensor model, in a first
/// session of its own.
pub fn glove_recording(wearer: &Wearer, motion: &Motion, seed: u64) -> Result<GloveRecording, GloveError> {
    let mut src = SimulatedSource::new(wearer.clone(), motion.clone(), seed, Pacing::AsFastAsPossible);
    let (rec, _) = record(&mut src, None)?;
    Ok(rec)
}

/// The glove recording of a motion as the next recording of `session`, whose clock then
/// moves past it and a pause of `pause_s`.
pub fn session_recording(
    wearer: &Wearer,
    session: &mut GloveSession,
    motion: &Motion,
    seed: u64,
    pause_s: f64,
) -> Result<GloveRecording, GloveError> {
    let mut src =
        SimulatedSource::in_session(wearer.clone(), session.clone(), motion.clone(), seed, Pacing::AsFastAsPossible);
    let (rec, _) = record(&mut src, None)?;
    *session = src.into_session(pause_s);
    Ok(rec)
}

/// The wearer of a set: the true profile drawn from the seed, the glove (drawn for the
/// realistic wearer), the flat hand, the imperfections.
pub fn wearer(opts: &SetOptions) -> Wearer {
    let rng = &mut stream(opts.seed, 1);
    let mut w = Wearer::draw(&opts.draw, rng);
    if let Some(g) = &opts.glove {
        w.sensors = SensorModel::draw(&w.profile, g, rng);
    }
    w.flat = crate::flat::draw_flat(&opts.flat, &mut stream(opts.seed, 5));
    w.imperfections = opts.imperfections;
    if let Some(h) = person_hand(opts) {
        w.hand = h;
    }
    w
}

/// The person's departures from the model's kinematics, when the options draw them.
fn person_hand(opts: &SetOptions) -> Option<HandQuirks> {
    opts.hand.as_ref().map(|d| draw_quirks(d, &mut stream(opts.seed, 6)))
}

/// The held-out rod test of a set's wearer (poses of their own, fewer per rod).
pub fn holdout_set(wearer: &Wearer, opts: &SetOptions) -> Result<PinchSet, GloveError> {
    let pinch = PinchOptions { poses_per_rod: opts.holdout_poses_per_rod, ..opts.pinch.clone() };
    crate::pinch::separation(wearer, &pinch, &mut stream(opts.seed, 4))
}

/// The demonstration options of the k-th demonstration: the person's squeeze of that
/// grasp when it varies, and the person's hand in that grasp (each finger's DIJ/PIJ
/// ratio of the grasp, the thumb's bend, the little finger's wander) as switched on.
pub fn demo_options(opts: &SetOptions, k: usize) -> DemoOptions {
    let mut d = opts.demo;
    if let (Some(draw), Some(person)) = (&opts.hand, person_hand(opts)) {
        let rng = &mut stream(opts.seed, 40 + k as u64);
        let grasp = HandQuirks { dij_per_pij: grasp_ratios(&person, draw, rng), ..person };
        d.hand = grasp.switched(&opts.imperfections);
        if d.hand.pinky_abd > 0.0 {
            d.pinky = Some(PinkyWander::draw(d.hand.pinky_abd, rng));
        }
    }
    if opts.imperfections.squeeze_variation {
        let rng = &mut stream(opts.seed, 20 + k as u64);
        let (lo, hi) = opts.squeeze_factor;
        let factor = if hi > lo { rng.gen_range(lo..=hi) } else { lo };
        let phases = [(); 3].map(|_| rng.gen_range(0.0..std::f64::consts::TAU));
        d.squeeze = Some(SqueezeVariation { factor, wander: opts.squeeze_wander, phases });
    }
    d
}

/// The calibration pinches of a set's wearer.
pub fn calibration_set(wearer: &Wearer, opts: &SetOptions) -> Result<PinchSet, GloveError> {
    crate::pinch::calibration(wearer, &opts.pinch, &mut stream(opts.seed, 2))
}

/// The separation test of a set's wearer.
pub fn separation_set(wearer: &Wearer, opts: &SetOptions) -> Result<PinchSet, GloveError> {
    crate::pinch::separation(wearer, &opts.pinch, &mut stream(opts.seed, 3))
}

/// Tip distances of pinch rows under a profile: (pair, thumb–pair distance, rod).
pub fn pinch_distances(profile: &HandProfile, rec: &GloveRecording) -> Vec<(Finger, f64, Option<f64>)> {
    waldo_hand::pair_distances(profile, &rec.rows)
}

/// The root mean square of some values (0 for none).
pub fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// The whole set, or nothing (`waldo simulate`): written into a staging folder beside
/// `out`, moved into place at the end; the summary names `out`.
pub fn simulate_set(out: &Path, opts: &SetOptions) -> Result<SetSummary, GloveError> {
    let stage = waldo_io::StagedDir::new(out)?;
    let mut s = write_set(stage.path(), opts)
        .map_err(|e| GloveError::Simulating { out: out.to_path_buf(), source: Box::new(e) })?;
    stage.commit()?;
    s.dir = out.to_path_buf();
    Ok(s)
}

impl SetSummary {
    /// `waldo simulate --json`'s document: the files and the truth's figures, for the
    /// `wearer` asked for (`opts` are its options, some imperfections maybe switched off).
    pub fn to_json(&self, opts: &SetOptions, wearer: WearerKind) -> serde_json::Value {
        use serde_json::json;
        let demos: Vec<_> = self
            .demos
            .iter()
            .map(|d| {
                json!({
                    "name": d.name,
                    "records": d.truth.rows.len(),
                    "max_gap_mm": d.report.max_gap_mm,
                    "max_tan_psi": d.report.max_tan_psi,
                    "rolling": d.report.rolling.iter().map(|p| json!({
                        "finger": p.finger.name(), "on_object_mm": p.on_object_mm, "on_tip_mm": p.on_tip_mm,
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
        json!({
            "out": self.dir.display().to_string(),
            "seed": opts.seed,
            "noise_free": wearer == WearerKind::NoiseFree,
            "wearer": wearer.name(),
            "imperfections": opts.imperfections.on(),
            "files": self.files.iter().map(|f| f.name.clone()).collect::<Vec<_>>(),
            "calibration_truth_rms_mm": self.calibration_truth_rms_mm,
            "separation_truth_rms_mm": self.separation_truth_rms_mm,
            "holdout_truth_rms_mm": self.holdout_truth_rms_mm,
            "demos": demos,
        })
    }
}

/// Write a complete set into `dir` (created if missing).
pub fn write_set(dir: &Path, opts: &SetOptions) -> Result<SetSummary, GloveError> {
    std::fs::create_dir_all(dir).map_err(|e| waldo_io::FileError::io(dir, e))?;
    let wearer = wearer(opts);
    let profile = wearer.profile;
    let mut files = Vec::new();
    let scale = crate::hand::hand_scale(&profile);
    let pause = opts.pause_s;

    let folder = DemoFolder::new(dir);
    profile.write(&folder.file(layout::TRUTH_HAND))?;
    files.push(SetFile {
        name: layout::TRUTH_HAND.into(),
        about: format!("the wearer's true hand profile (waldo-hand/1), what calibration should find; lengths {scale:.3} × the defaults"),
    });

    // Session 1: the calibration's.
    let mut session = GloveSession::new(&wearer, 0, &mut stream(opts.seed, 10));
    let cal = calibration_set(&wearer, opts)?;
    let cal_rec = session_recording(&wearer, &mut session, &cal.motion, noise_seed(opts.seed, 0), pause)?;
    cal_rec.write(&folder.file(layout::CALIBRATION))?;
    let cal_rms = rms(pinch_distances(&profile, &cal_rec).into_iter().map(|(_, d, _)| d));
    let pairs: Vec<&str> = opts.pinch.pairs.iter().map(|f| f.name()).collect();
    files.push(SetFile {
        name: layout::CALIBRATION.into(),
        about: format!(
            "calibration pinches (Sec. 4.2.1, 4.2.2): the thumb against the {}, {} poses each, `pair` filled; RMS tip distance under the true profile {cal_rms:.2} mm",
            pairs.join(", "),
            opts.pinch.poses_per_pair
        ),
    });

    let sep = separation_set(&wearer, opts)?;
    let sep_rec = session_recording(&wearer, &mut session, &sep.motion, noise_seed(opts.seed, 1), pause)?;
    sep_rec.write(&folder.file(layout::SEPARATION))?;
    let sep_rms = rms(pinch_distances(&profile, &sep_rec).into_iter().map(|(_, d, s)| d - s.unwrap_or(0.0)));
    files.push(SetFile {
        name: layout::SEPARATION.into(),
        about: format!(
            "separation test (Sec. 4.2.1.4): rods of {} mm between the thumb and the {}, {} poses each, `separation_mm` filled; RMS (tip distance − rod) under the true profile {sep_rms:.2} mm",
            crate::pinch::RODS_MM.map(|r| r.to_string()).join(", "),
            crate::pinch::ROD_FINGERS.map(|f| f.name()).join(" and the "),
            opts.pinch.poses_per_rod
        ),
    });

    let flat = |k: u64| flat_motion(&wearer.flat, &opts.flat, &mut stream(opts.seed, 30 + k));
    let rec = session_recording(&wearer, &mut session, &flat(0), noise_seed(opts.seed, 100), pause)?;
    rec.write(&folder.file(layout::FLAT))?;
    files.push(SetFile {
        name: layout::FLAT.into(),
        about: format!(
            "the flat hand on a table at the end of the calibration session ({} s): the reference of a re-zero",
            opts.flat.seconds
        ),
    });

    // Session 2: the glove put on again, each demonstration after a flat hand, then a
    // rod test held out from the calibration.
    let mut session = GloveSession::new(&wearer, 1, &mut stream(opts.seed, 11));
    let model = HandModel::new(profile);
    let demos = crate::demo::all_with(&model, |k| demo_options(opts, k))?;
    for (k, d) in demos.iter().enumerate() {
        let rec = session_recording(
            &wearer,
            &mut session,
            &flat(1 + k as u64),
            noise_seed(opts.seed, 110 + k as u64),
            pause,
        )?;
        rec.write(&folder.demo(&d.name, DemoFile::Flat))?;
        let rec = session_recording(&wearer, &mut session, &d.motion, noise_seed(opts.seed, 2 + k as u64), pause)?;
        rec.write(&folder.demo(&d.name, DemoFile::Glove))?;
        d.scene.write(&folder.demo(&d.name, DemoFile::Scene))?;
        d.write_truth(&folder.demo(&d.name, DemoFile::Truth))?;
        let secs = d.truth.rows.last().map_or(0.0, |r| r.t);
        files.push(SetFile {
            name: DemoFile::Flat.name(&d.name),
            about: "the flat hand just before the demonstration, in the session after the calibration's".into(),
        });
        files.push(SetFile {
            name: DemoFile::Glove.name(&d.name),
            about: format!(
                "glove recording of the demonstration: {} ({secs} s at {} Hz)",
                d.description, opts.demo.rate_hz
            ),
        });
        files.push(SetFile {
            name: DemoFile::Scene.name(&d.name),
            about: format!("its scene (waldo-scene/1): the {} at its true initial pose", d.scene.object.name()),
        });
        let worst = d.report.rolling.iter().filter(|p| p.on_object_mm >= 1.0).map(|p| p.mismatch()).fold(0.0, f64::max);
        files.push(SetFile {
            name: DemoFile::Truth.name(&d.name),
            about: format!(
                "its true object trajectory (one row per record) with the true fingertip points (tip_<finger>_x..z); fingertips within {:.1e} mm of r, rolling path mismatch ≤ {:.1e}",
                d.report.max_gap_mm, worst
            ),
        });
    }

    let rec = session_recording(&wearer, &mut session, &flat(9), noise_seed(opts.seed, 120), pause)?;
    rec.write(&folder.file(layout::SEPARATION_HOLDOUT_FLAT))?;
    files.push(SetFile {
        name: layout::SEPARATION_HOLDOUT_FLAT.into(),
        about: "the flat hand just before the held-out rod test".into(),
    });
    let hold = holdout_set(&wearer, opts)?;
    let hold_rec = session_recording(&wearer, &mut session, &hold.motion, noise_seed(opts.seed, 121), pause)?;
    hold_rec.write(&folder.file(layout::SEPARATION_HOLDOUT))?;
    let hold_rms = rms(pinch_distances(&profile, &hold_rec).into_iter().map(|(_, d, s)| d - s.unwrap_or(0.0)));
    files.push(SetFile {
        name: layout::SEPARATION_HOLDOUT.into(),
        about: format!(
            "a rod test held out from the calibration, after the demonstrations: the same rods, {} poses each, new poses; RMS (tip distance − rod) under the true profile {hold_rms:.2} mm",
            opts.holdout_poses_per_rod
        ),
    });

    files.push(SetFile { name: layout::README.into(), about: "this list".into() });
    write_readme(dir, opts, &files)?;
    Ok(SetSummary {
        dir: dir.to_path_buf(),
        files,
        profile,
        calibration_truth_rms_mm: cal_rms,
        separation_truth_rms_mm: sep_rms,
        holdout_truth_rms_mm: hold_rms,
        demos,
    })
}

/// Write the set's `README.md`: how it was made, then one line per file of `files` (the
/// README's own entry among them).
fn write_readme(dir: &Path, opts: &SetOptions, files: &[SetFile]) -> Result<(), GloveError> {
    let mut readme = String::new();
    let _ = writeln!(readme, "# waldo simulated data set\n");
    let _ = writeln!(
        readme,
        "Made by `waldo simulate --seed {}{}`: one simulated glove wearer, deterministic in the seed. Imperfections: {}.\n",
        opts.seed,
        {
            let kind = opts.wearer_kind();
            let default = kind.options(opts.seed).imperfections.on();
            let on = opts.imperfections.on();
            let off: Vec<&str> = default.iter().copied().filter(|n| !on.contains(n)).collect();
            let wearer = if kind == WearerKind::Realistic { String::new() } else { format!(" --wearer {}", kind.name()) };
            let without = if off.is_empty() { String::new() } else { format!(" --without {}", off.join(",")) };
            wearer + &without
        },
        describe(&opts.imperfections)
    );
    let _ = writeln!(
        readme,
        "Two sessions of the glove: the calibration's (`{}`, `{}`, `{}`), then, the glove put on again, each demonstration after a flat hand, and a held-out rod test (`{}` after `{}`).\n",
        layout::CALIBRATION,
        layout::SEPARATION,
        layout::FLAT,
        layout::SEPARATION_HOLDOUT,
        layout::SEPARATION_HOLDOUT_FLAT
    );
    for f in files.iter().filter(|f| f.name != layout::README) {
        let _ = writeln!(readme, "- `{}`: {}", f.name, f.about);
    }
    Ok(waldo_io::write_atomic(&dir.join(layout::README), readme.as_bytes())?)
}

fn describe(i: &Imperfections) -> String {
    let on = i.on();
    if on.is_empty() {
        "none (noise-free records)".into()
    } else {
        on.join(", ")
    }
}
