//! Human hand landmarks: MediaPipe's 21 points per frame (wrist, then four per digit,
//! thumb to little finger), as a CSV of `frame,joint,x,y,z` rows in metres in the wrist
//! frame (+z from the wrist to the middle finger's knuckle, +y toward the index and the
//! thumb, +x out of the palm), `joint` a landmark's name or its index 0..20. Frame k is
//! at k/30 s unless a `t` column is given. Points are kept in mm inside.

use std::path::Path;

use nalgebra::Point3;
use waldo_io::{finite_field, CsvProblem, CsvRecords, FileError};

/// MediaPipe's landmark names, by index.
pub const LANDMARKS: [&str; 21] = [
    "wrist",
    "thumb_cmc",
    "thumb_mcp",
    "thumb_ip",
    "thumb_tip",
    "index_mcp",
    "index_pip",
    "index_dip",
    "index_tip",
    "middle_mcp",
    "middle_pip",
    "middle_dip",
    "middle_tip",
    "ring_mcp",
    "ring_pip",
    "ring_dip",
    "ring_tip",
    "pinky_mcp",
    "pinky_pip",
    "pinky_dip",
    "pinky_tip",
];

/// The frame rate of a sequence without a `t` column (frames per second).
pub const DEFAULT_FPS: f64 = 30.0;

/// One frame of landmarks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanFrame {
    /// The frame's number in the file.
    pub frame: u64,
    /// Its time (s).
    pub t: f64,
    /// The 21 landmarks (mm, wrist frame).
    pub points: [Point3<f64>; 21],
}

/// A landmark by name or by number.
pub fn landmark(s: &str) -> Option<usize> {
    LANDMARKS.iter().position(|n| *n == s).or_else(|| s.parse::<usize>().ok().filter(|i| *i < 21))
}

/// Read a landmark sequence. Every frame must give all 21 landmarks, once each, in rows
/// that follow each other; frames come in increasing order.
pub fn read_landmarks(path: &Path) -> Result<Vec<HumanFrame>, FileError> {
    let bytes = waldo_io::read_bytes(path)?;
    parse_landmarks(&bytes, path)
}

/// [`read_landmarks`] from bytes; `path` names them in errors.
pub fn parse_landmarks(bytes: &[u8], path: &Path) -> Result<Vec<HumanFrame>, FileError> {
    let bad = |p: CsvProblem| FileError::csv(path, p);
    let mut csv = CsvRecords::new(bytes).map_err(bad)?;
    let col = |name: &str| csv.headers().iter().position(|h| h == name);
    let mut cols = [0usize; 5];
    for (k, name) in ["frame", "joint", "x", "y", "z"].iter().enumerate() {
        cols[k] = col(name).ok_or_else(|| bad(csv.header_problem(name, "the column is missing from the header")))?;
    }
    let t_col = col("t");
    let mut frames: Vec<HumanFrame> = Vec::new();
    let mut current: Option<(HumanFrame, [bool; 21], u64)> = None;
    let finish = |cur: Option<(HumanFrame, [bool; 21], u64)>, frames: &mut Vec<HumanFrame>| -> Result<(), FileError> {
        if let Some((f, seen, line)) = cur {
            if let Some(missing) = seen.iter().position(|s| !s) {
                return Err(FileError::Csv {
                    path: path.to_path_buf(),
                    line,
                    column: "joint".into(),
                    msg: format!("frame {} has no `{}` landmark", f.frame, LANDMARKS[missing]),
                });
            }
            frames.push(f);
        }
        Ok(())
    };
    while let Some((line, rec)) = csv.next_record().map_err(bad)? {
        let problem =
            |column: &str, msg: String| FileError::Csv { path: path.to_path_buf(), line, column: column.into(), msg };
        let frame: u64 =
            rec[cols[0]].parse().map_err(|_| problem("frame", format!("`{}` is not a frame number", &rec[cols[0]])))?;
        let joint = landmark(&rec[cols[1]]).ok_or_else(|| {
            problem("joint", format!("`{}` is no MediaPipe landmark (wrist … pinky_tip, or 0..20)", &rec[cols[1]]))
        })?;
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = finite_field(&rec[cols[2 + k]]).map_err(|m| problem(["x", "y", "z"][k], m))?;
            if v[k].abs() > 1e3 {
                return Err(problem(["x", "y", "z"][k], format!("{} m is not a hand's landmark", v[k])));
            }
        }
        let t = match t_col {
            Some(c) => finite_field(&rec[c]).map_err(|m| problem("t", m))?,
            None => frame as f64 / DEFAULT_FPS,
        };
        let same = current.as_ref().is_some_and(|(f, ..)| f.frame == frame);
        if !same {
            if let Some((prev, ..)) = &current {
                if frame <= prev.frame || t <= prev.t {
                    return Err(problem(
                        "frame",
                        format!("frame {frame} (t = {t} s) does not follow frame {} (t = {} s)", prev.frame, prev.t),
                    ));
                }
            }
            finish(current.take(), &mut frames)?;
            current = Some((HumanFrame { frame, t, points: [Point3::origin(); 21] }, [false; 21], line));
        }
        let (f, seen, last) = current.as_mut().expect("a frame is open");
        if seen[joint] {
            return Err(problem("joint", format!("frame {frame} gives `{}` twice", LANDMARKS[joint])));
        }
        seen[joint] = true;
        *last = line;
        f.points[joint] = Point3::new(v[0], v[1], v[2]) * 1000.0;
    }
    finish(current.take(), &mut frames)?;
    if frames.is_empty() {
        return Err(FileError::Csv {
            path: path.to_path_buf(),
            line: 1,
            column: "(row)".into(),
            msg: "no frame".into(),
        });
    }
    Ok(frames)
}

/// The landmarks a glove recording makes through a hand profile: the hand model's joint
/// frames placed as MediaPipe's landmarks (the thumb's ABD, MPJ and IJ frames and its tip
/// for `thumb_cmc` … `thumb_tip`; each finger's knuckle, PIJ, DIJ and tip for `_mcp` …
/// `_tip`), and for the wrist, which the model does not have, a point 10 mm proximal of
/// the middle finger's metacarpal base. They are then expressed in the wrist frame
/// MediaPipe's sequences use: +z from the wrist to the middle knuckle, +x out of the palm
/// (the model's y made square to z), +y = z × x, toward the index and the thumb. Frame k
/// is the recording's row k, at its time (or k / 100 s).
pub fn glove_landmarks(rows: &[waldo_hand::GloveRow], profile: &waldo_hand::HandProfile) -> Vec<HumanFrame> {
    use waldo_hand::data::{finger_frame, thumb_frame};
    use waldo_hand::{forward_kinematics_record, Finger, HandData, HandModel};
    let model = HandModel::new(*profile);
    let mut data = HandData::new();
    let mut out = Vec::with_capacity(rows.len());
    let at = |f: &waldo_hand::Frame| Point3::from(f.translation.vector);
    for (k, row) in rows.iter().enumerate() {
        forward_kinematics_record(&model, &mut data, &row.record);
        let mut p = [Point3::origin(); 21];
        let th = &data.thumb;
        p[1] = at(&th[thumb_frame::ABD]);
        p[2] = at(&th[thumb_frame::MPJ]);
        p[3] = at(&th[thumb_frame::IJ]);
        p[4] = at(&th[thumb_frame::TIP]);
        for (i, f) in Finger::PARALLEL.iter().enumerate() {
            let fr = &data.fingers[f.parallel_index().expect("a parallel finger")];
            p[5 + 4 * i] = at(&fr[finger_frame::ABD]);
            p[6 + 4 * i] = at(&fr[finger_frame::PIJ]);
            p[7 + 4 * i] = at(&fr[finger_frame::DIJ]);
            p[8 + 4 * i] = at(&fr[finger_frame::TIP]);
        }
        p[0] = Point3::new(-10.0, 0.0, profile.middle.base_z);
        let z = (p[9] - p[0]).normalize();
        let y_model = nalgebra::Vector3::y();
        let x = (y_model - z * y_model.dot(&z)).normalize();
        let y = z.cross(&x);
        let wrist = p[0];
        let points = p.map(|q| {
            let d = q - wrist;
            Point3::new(d.dot(&x), d.dot(&y), d.dot(&z))
        });
        out.push(HumanFrame { frame: k as u64, t: row.t.unwrap_or(k as f64 / 100.0), points });
    }
    out
}
