//! Object trajectories (spec `scene-and-trajectory.md`): a CSV file with the header
//!
//! ```text
//! t,x,y,z,qw,qx,qy,qz,contact_thumb,contact_index,contact_middle,contact_ring,contact_pinky
//! ```
//!
//! and one row per glove record: the time (s), the object's pose after that record was
//! processed (position mm, orientation quaternion [w, x, y, z]) and which fingers are in
//! contact (0 or 1). Further columns may follow; reading locates the named columns (in
//! any order), ignores others and is all-or-nothing: the first problem is an error that
//! names the file, the 1-based line (header = 1) and the column. Quaternions are
//! normalised on reading (a zero quaternion is an error). Writing puts the named columns
//! first, in the order above, numbers in Rust's shortest round-trip form.

use std::io::Read;
use std::path::Path;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::error::SceneError;

/// The spec's column names, in order.
pub const TRAJECTORY_COLUMNS: [&str; 13] = [
    "t",
    "x",
    "y",
    "z",
    "qw",
    "qx",
    "qy",
    "qz",
    "contact_thumb",
    "contact_index",
    "contact_middle",
    "contact_ring",
    "contact_pinky",
];

/// One row: the object's state after one glove record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryRow {
    /// Time (s).
    pub t: f64,
    /// Object frame → hand base frame.
    pub pose: Isometry3<f64>,
    /// Whether each finger (thumb first) is in contact.
    pub contacts: [bool; 5],
}

/// A whole object trajectory.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    pub rows: Vec<TrajectoryRow>,
}

impl Trajectory {
    /// Read a trajectory CSV file.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let file = std::fs::File::open(path).map_err(|source| SceneError::Io { path: path.to_path_buf(), source })?;
        Self::from_reader(file, path)
    }

    /// Read trajectory CSV text; `path` only names the source in errors.
    pub fn from_reader<R: Read>(reader: R, path: &Path) -> Result<Self, SceneError> {
        let err = |line: u64, column: &str, msg: String| SceneError::Csv {
            path: path.to_path_buf(),
            line,
            column: column.to_string(),
            msg,
        };
        let mut rdr = csv::ReaderBuilder::new().has_headers(true).flexible(true).trim(csv::Trim::All).from_reader(reader);
        let headers = rdr.headers().map_err(|e| err(1, "(header)", format!("cannot read the header: {e}")))?.clone();
        let mut col = [usize::MAX; 13];
        for (i, name) in headers.iter().enumerate() {
            let name = name.trim_start_matches('\u{feff}');
            if let Some(k) = TRAJECTORY_COLUMNS.iter().position(|n| *n == name) {
                if col[k] != usize::MAX {
                    return Err(err(1, name, "the column appears twice in the header".into()));
                }
                col[k] = i;
            }
        }
        if let Some(k) = col.iter().position(|c| *c == usize::MAX) {
            return Err(err(1, TRAJECTORY_COLUMNS[k], "the column is missing from the header".into()));
        }
        let n_cols = headers.len();
        let mut rows = Vec::new();
        let mut rec = csv::StringRecord::new();
        loop {
            match rdr.read_record(&mut rec) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => {
                    let line = e.position().map(|p| p.line()).unwrap_or(0);
                    return Err(err(line, "(row)", format!("malformed CSV: {e}")));
                }
            }
            let line = rec.position().map(|p| p.line()).unwrap_or(0);
            if rec.len() != n_cols {
                let column = headers.get(rec.len()).unwrap_or("(row)");
                return Err(err(line, column, format!("the row has {} fields, the header {}", rec.len(), n_cols)));
            }
            let mut v = [0.0; 13];
            for k in 0..13 {
                let s = &rec[col[k]];
                let name = TRAJECTORY_COLUMNS[k];
                v[k] = match s.parse::<f64>() {
                    Ok(x) if x.is_finite() => x,
                    Ok(x) => return Err(err(line, name, format!("`{s}` is not a finite number ({x})"))),
                    Err(_) if s.is_empty() => return Err(err(line, name, "the value is empty".into())),
                    Err(_) => return Err(err(line, name, format!("`{s}` is not a number"))),
                };
            }
            let q = Quaternion::new(v[4], v[5], v[6], v[7]);
            if !(q.norm() > 1e-12) {
                return Err(err(line, "qw", "the quaternion (qw, qx, qy, qz) is zero".into()));
            }
            let mut contacts = [false; 5];
            for f in 0..5 {
                contacts[f] = match v[8 + f] {
                    0.0 => false,
                    1.0 => true,
                    x => return Err(err(line, TRAJECTORY_COLUMNS[8 + f], format!("a contact flag is 0 or 1, got {x}"))),
                };
            }
            rows.push(TrajectoryRow {
                t: v[0],
                pose: Isometry3::from_parts(Translation3::new(v[1], v[2], v[3]), unit(q)),
                contacts,
            });
        }
        Ok(Trajectory { rows })
    }

    /// The trajectory as CSV text (the spec's columns only).
    pub fn to_csv_string(&self) -> String {
        let mut s = String::with_capacity(128 + self.rows.len() * 160);
        s.push_str(&TRAJECTORY_COLUMNS.join(","));
        s.push('\n');
        for r in &self.rows {
            write_row(&mut s, r);
            s.push('\n');
        }
        s
    }

    /// Write the trajectory atomically.
    pub fn write(&self, path: &Path) -> Result<(), SceneError> {
        Ok(waldo_hand::profile::write_atomic(path, self.to_csv_string().as_bytes())?)
    }
}

/// A unit quaternion from a non-zero one; already-unit input is kept bit for bit.
fn unit(q: Quaternion<f64>) -> UnitQuaternion<f64> {
    if (q.norm() - 1.0).abs() <= 4.0 * f64::EPSILON {
        UnitQuaternion::new_unchecked(q)
    } else {
        UnitQuaternion::from_quaternion(q)
    }
}

/// Append one row's spec columns (no newline) to `s`.
pub fn write_row(s: &mut String, r: &TrajectoryRow) {
    use std::fmt::Write;
    let p = r.pose.translation.vector;
    let q = r.pose.rotation.quaternion();
    let _ = write!(s, "{},{},{},{},{},{},{},{}", r.t, p.x, p.y, p.z, q.w, q.i, q.j, q.k);
    for c in r.contacts {
        s.push_str(if c { ",1" } else { ",0" });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn read(t: &str) -> Result<Trajectory, SceneError> {
        Trajectory::from_reader(t.as_bytes(), Path::new("traj.csv"))
    }
    const HEAD: &str = "t,x,y,z,qw,qx,qy,qz,contact_thumb,contact_index,contact_middle,contact_ring,contact_pinky";

    #[test]
    fn write_then_read_is_exact() {
        let mut tr = Trajectory::default();
        for i in 0..20 {
            let a = i as f64 * 0.0123456789;
            tr.rows.push(TrajectoryRow {
                t: i as f64 / 100.0,
                pose: Isometry3::new(Vector3::new(60.0 + a, 45.0 - a / 3.0, -10.0), Vector3::new(0.1, a, -0.2 * a)),
                contacts: [true, i % 2 == 0, true, false, i == 7],
            });
        }
        let text = tr.to_csv_string();
        assert!(text.starts_with(&format!("{HEAD}\n")));
        let back = read(&text).unwrap();
        assert_eq!(back.rows.len(), 20);
        for (a, b) in tr.rows.iter().zip(&back.rows) {
            assert_eq!(a.t, b.t);
            assert_eq!(a.contacts, b.contacts);
            assert_eq!(a.pose.translation, b.pose.translation);
            assert!(a.pose.rotation.angle_to(&b.pose.rotation) < 1e-15);
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        tr.write(&path).unwrap();
        assert_eq!(Trajectory::read(&path).unwrap().rows.len(), 20);
    }

    #[test]
    fn extra_columns_any_order_and_normalised_quaternions() {
        let t = "note,qz,qy,qx,qw,contact_pinky,contact_ring,contact_middle,contact_index,contact_thumb,z,y,x,t,extra\n\
                 a,0,0,0,2,0,0,1,1,1,3,2,1,0.5,9\n";
        let tr = read(t).unwrap();
        let r = tr.rows[0];
        assert_eq!(r.t, 0.5);
        assert_eq!(r.pose.translation.vector, Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(r.pose.rotation.quaternion().w, 1.0);
        assert_eq!(r.contacts, [true, true, true, false, false]);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let row = "0,1,2,3,1,0,0,0,1,1,0,0,0";
        let cases = [
            (HEAD.replace(",qz", ""), "qz", 1),
            (format!("{HEAD}\n{row}\n{}", row.replace("0,1,2,3", "0,1,abc,3")), "y", 3),
            (format!("{HEAD}\n{}", row.replace("0,1,2,3", "0,1,NaN,3")), "y", 2),
            (format!("{HEAD}\n{}", row.replace(",1,0,0,0,1", ",0,0,0,0,1")), "qw", 2),
            (format!("{HEAD}\n{}", row.replace("1,1,0,0,0", "1,2,0,0,0")), "contact_index", 2),
            (format!("{HEAD}\n0,1,2\n"), "z", 2),
            (format!("{HEAD}\n{row},5\n"), "(row)", 2),
        ];
        for (text, col, line) in cases {
            let e = read(&text).unwrap_err().to_string();
            assert!(e.contains("traj.csv") && e.contains(&format!("line {line}")) && e.contains(&format!("`{col}`")), "{col}: {e}");
        }
    }
}
