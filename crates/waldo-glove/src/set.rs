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

use crate::demo::{Demo, DemoOptions};
use crate::error::GloveError;
use crate::pinch::{PinchOptions, PinchSet};
use crate::simulated::{Motion, SimulatedSource};
use crate::source::{record, Pacing};
use crate::wearer::{Imperfections, ProfileDraw, Wearer};

/// Options of a simulated data set.
#[derive(Debug, Clone, PartialEq)]
pub struct SetOptions {
    pub seed: u64,
    /// The glove's imperfections (noise, quantisation, TR saturation, soft fingertips).
    pub imperfections: Imperfections,
    pub draw: ProfileDraw,
    pub pinch: PinchOptions,
    pub demo: DemoOptions,
}

impl SetOptions {
    /// The defaults with this seed; `noise_free` switches every imperfection off.
    pub fn new(seed: u64, noise_free: bool) -> Self {
        SetOptions {
            seed,
            imperfections: if noise_free { Imperfections::none() } else { Imperfections::all() },
            draw: ProfileDraw::default(),
            pinch: PinchOptions::default(),
            demo: DemoOptions::default(),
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

/// The glove recording of a motion through the wearer's sensor model.
pub fn glove_recording(wearer: &Wearer, motion: &Motion, seed: u64) -> Result<GloveRecording, GloveError> {
    let mut src = SimulatedSource::new(wearer.clone(), motion.clone(), seed, Pacing::AsFastAsPossible);
    let (rec, _) = record(&mut src, None)?;
    Ok(rec)
}

/// The wearer of a set: the true profile drawn from the seed, the glove's imperfections.
pub fn wearer(opts: &SetOptions) -> Wearer {
    let mut w = Wearer::draw(&opts.draw, &mut stream(opts.seed, 1));
    w.imperfections = opts.imperfections;
    w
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

fn rms(v: impl Iterator<Item = f64>) -> f64 {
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

/// Write a complete set into `dir` (created if missing).
pub fn write_set(dir: &Path, opts: &SetOptions) -> Result<SetSummary, GloveError> {
    std::fs::create_dir_all(dir).map_err(|e| waldo_io::FileError::io(dir, e))?;
    let wearer = wearer(opts);
    let profile = wearer.profile;
    let mut files = Vec::new();
    let scale = crate::hand::hand_scale(&profile);

    let folder = DemoFolder::new(dir);
    profile.write(&folder.file(layout::TRUTH_HAND))?;
    files.push(SetFile {
        name: layout::TRUTH_HAND.into(),
        about: format!("the wearer's true hand profile (waldo-hand/1), what calibration should find; lengths {scale:.3} × the defaults"),
    });

    let cal = calibration_set(&wearer, opts)?;
    let cal_rec = glove_recording(&wearer, &cal.motion, noise_seed(opts.seed, 0))?;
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
    let sep_rec = glove_recording(&wearer, &sep.motion, noise_seed(opts.seed, 1))?;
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

    let model = HandModel::new(profile);
    let demos = crate::demo::all(&model, &opts.demo)?;
    for (k, d) in demos.iter().enumerate() {
        let rec = glove_recording(&wearer, &d.motion, noise_seed(opts.seed, 2 + k as u64))?;
        rec.write(&folder.demo(&d.name, DemoFile::Glove))?;
        d.scene.write(&folder.demo(&d.name, DemoFile::Scene))?;
        d.write_truth(&folder.demo(&d.name, DemoFile::Truth))?;
        let secs = d.truth.rows.last().map_or(0.0, |r| r.t);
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

    files.push(SetFile { name: layout::README.into(), about: "this list".into() });
    write_readme(dir, opts, &files)?;
    Ok(SetSummary {
        dir: dir.to_path_buf(),
        files,
        profile,
        calibration_truth_rms_mm: cal_rms,
        separation_truth_rms_mm: sep_rms,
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
        if opts.imperfections == Imperfections::none() { " --noise-free" } else { "" },
        describe(&opts.imperfections)
    );
    for f in files.iter().filter(|f| f.name != layout::README) {
        let _ = writeln!(readme, "- `{}`: {}", f.name, f.about);
    }
    Ok(waldo_io::write_atomic(&dir.join(layout::README), readme.as_bytes())?)
}

fn describe(i: &Imperfections) -> String {
    let mut v = Vec::new();
    if i.noise {
        v.push("sensor noise");
    }
    if i.quantisation {
        v.push("quantisation (0.2°–0.85°)");
    }
    if i.tr_nonlinear {
        v.push("saturating thumb TR sensor");
    }
    if i.deformation {
        v.push("soft fingertips in pinches");
    }
    if v.is_empty() {
        "none (noise-free records)".into()
    } else {
        v.join(", ")
    }
}
