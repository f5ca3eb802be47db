//! Sources of glove records behind one trait, and recording any source to CSV.
//!
//! A [`GloveSource`] is a stream of [`TimedRecord`]s: 22 raw sensor values with a time
//! stamp. `next_record` blocks until the next record is there, the way a serial device
//! read does, and reports trouble as a [`SourceError`] that says whether the stream can
//! go on: a dropped record or a corrupt one is recoverable (call again for the next),
//! a failed source is not. `Ok(None)` is the end of the stream.
//!
//! Implementations here: [`ReplaySource`] (a glove CSV file, at its recorded timing or as
//! fast as possible) and [`crate::SimulatedSource`] (the simulated wearer). A real device
//! driver fits the same shape: a blocking read of one frame, a checksum or framing error
//! as `Corrupt`, a sequence-number gap as `Dropped`, an unplugged port as `Failed`.

use std::path::Path;
use std::time::{Duration, Instant};

use thiserror::Error;
use waldo_hand::{Finger, GloveCsvReader, GloveRecord, GloveRecording, GloveRow, HandError};
use waldo_io::FileError;

/// One glove record as a source delivers it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedRecord {
    /// Time stamp (s). Devices and the simulator always stamp; a replayed file without a
    /// `t` column gives `None` (its rows are taken to be 1/100 s apart).
    pub t: Option<f64>,
    /// The 22 raw sensor values.
    pub record: GloveRecord,
    /// Calibration recordings: the finger touching the thumb (`pair` of the glove CSV,
    /// `docs/formats.md`).
    pub pair: Option<Finger>,
    /// Separation tests: the known tip distance (`separation_mm` of the glove CSV,
    /// `docs/formats.md`).
    pub separation_mm: Option<f64>,
}

impl TimedRecord {
    /// A plain record with a time stamp.
    pub fn new(t: f64, record: GloveRecord) -> Self {
        TimedRecord { t: Some(t), record, pair: None, separation_mm: None }
    }

    fn to_row(self) -> GloveRow {
        GloveRow { t: self.t, pair: self.pair, separation_mm: self.separation_mm, record: self.record, line: 0 }
    }

    fn from_row(r: &GloveRow) -> Self {
        TimedRecord { t: r.t, record: r.record, pair: r.pair, separation_mm: r.separation_mm }
    }
}

/// What went wrong reading a source.
#[derive(Debug, Error)]
pub enum SourceError {
    /// Records were lost (a missed frame, a read timeout); the stream goes on.
    #[error("{source_name}: {count} record(s) dropped{}", after.map(|t| format!(" after t = {t} s")).unwrap_or_default())]
    Dropped { source_name: String, count: u64, after: Option<f64> },
    /// A record arrived but cannot be used; the stream goes on with the next one.
    /// `line` is the 1-based line of a file (header = 1), when there is one.
    #[error("{source_name}: {}column `{column}`: {msg}", line.map(|l| format!("line {l}, ")).unwrap_or_default())]
    Corrupt { source_name: String, line: Option<u64>, column: String, msg: String },
    /// The source cannot go on (unreadable file, device gone); `source` says why.
    #[error("{}", failed_message(source_name, source.as_ref()))]
    Failed {
        source_name: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
}

/// The source's name, then why it failed: once, when the cause names the source itself
/// (a file error names its file).
fn failed_message(name: &str, source: &(dyn std::error::Error + Send + Sync + 'static)) -> String {
    let why = source.to_string();
    if why.starts_with(name) {
        why
    } else {
        format!("{name}: {why}")
    }
}

impl SourceError {
    /// Whether calling `next_record` again can give more records.
    pub fn is_recoverable(&self) -> bool {
        !matches!(self, SourceError::Failed { .. })
    }
}

/// A stream of timestamped glove records.
pub trait GloveSource {
    /// The next record, blocking until it is due; `Ok(None)` at the end of the stream.
    fn next_record(&mut self) -> Result<Option<TimedRecord>, SourceError>;
    /// A name for messages: a file path, a device, `simulated wearer`.
    fn name(&self) -> &str;
}

/// When a replayed or simulated source delivers its records.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// Every record as soon as it is asked for.
    AsFastAsPossible,
    /// At the recorded time stamps, scaled by `speed` (1 = real time), measured from the
    /// first record (a `std::thread::sleep` until each record is due).
    Recorded { speed: f64 },
}

/// Sleeps until records are due under a [`Pacing`].
#[derive(Debug, Clone)]
pub(crate) struct Pacer {
    pacing: Pacing,
    start: Option<(Instant, f64)>,
}

impl Pacer {
    pub(crate) fn new(pacing: Pacing) -> Self {
        Pacer { pacing, start: None }
    }

    /// Wait until a record stamped `t` is due.
    pub(crate) fn wait(&mut self, t: f64) {
        let Pacing::Recorded { speed } = self.pacing else { return };
        if !(speed.is_finite() && speed > 0.0) {
            return;
        }
        let (t0_instant, t0) = *self.start.get_or_insert((Instant::now(), t));
        let due = (t - t0) / speed;
        if due.is_finite() && due > 0.0 {
            let target = t0_instant + Duration::from_secs_f64(due);
            let now = Instant::now();
            if target > now {
                std::thread::sleep(target - now);
            }
        }
    }
}

/// The nominal record period of a recording without time stamps (`docs/formats.md`:
/// the row's index / 100).
pub const NOMINAL_PERIOD_S: f64 = 0.01;

enum Rows {
    Memory { rows: Vec<GloveRow>, next: usize },
    File(Box<FileRows>),
}

struct FileRows {
    reader: GloveCsvReader,
    failed: bool,
}

/// Replays a glove recording: rows in file order, at their recorded timing or as fast as
/// possible.
pub struct ReplaySource {
    name: String,
    rows: Rows,
    pacer: Pacer,
    index: u64,
}

impl ReplaySource {
    /// Replay rows already read (e.g. by `GloveRecording::read`, which refuses a whole
    /// file with a bad row).
    pub fn from_recording(recording: GloveRecording, name: &str, pacing: Pacing) -> Self {
        ReplaySource {
            name: name.to_string(),
            rows: Rows::Memory { rows: recording.rows, next: 0 },
            pacer: Pacer::new(pacing),
            index: 0,
        }
    }

    /// Stream a glove CSV file row by row. The header is checked now (a missing sensor
    /// column fails here); a bad row later is a recoverable [`SourceError::Corrupt`]
    /// naming its line and column, and the stream goes on with the next row, as a device
    /// driver skips a corrupt frame. The file is read by `waldo_hand`'s glove CSV reader,
    /// with its checks (the glove CSV of `docs/formats.md`), line numbers under any line
    /// end, blank lines skipped and trailing empty fields ignored.
    pub fn open(path: &Path, pacing: Pacing) -> Result<Self, SourceError> {
        let name = path.display().to_string();
        let failed = |e: HandError| SourceError::Failed { source_name: name.clone(), source: Box::new(e) };
        let bytes = waldo_io::read_bytes(path).map_err(|e| failed(e.into()))?;
        let reader = GloveCsvReader::new(&bytes, path).map_err(failed)?;
        Ok(ReplaySource {
            name,
            rows: Rows::File(Box::new(FileRows { reader, failed: false })),
            pacer: Pacer::new(pacing),
            index: 0,
        })
    }
}

impl FileRows {
    fn next(&mut self, name: &str) -> Result<Option<TimedRecord>, SourceError> {
        if self.failed {
            return Ok(None);
        }
        match self.reader.next_row() {
            Ok(row) => Ok(row.as_ref().map(TimedRecord::from_row)),
            Err(HandError::File(FileError::Csv { line, column, msg, .. })) => {
                Err(SourceError::Corrupt { source_name: name.into(), line: Some(line), column, msg })
            }
            Err(e) => {
                self.failed = true;
                Err(SourceError::Failed { source_name: name.into(), source: Box::new(e) })
            }
        }
    }
}

impl GloveSource for ReplaySource {
    fn next_record(&mut self) -> Result<Option<TimedRecord>, SourceError> {
        let out = match &mut self.rows {
            Rows::Memory { rows, next } => {
                let r = rows.get(*next).map(TimedRecord::from_row);
                *next += 1;
                r
            }
            Rows::File(f) => {
                let r = f.next(&self.name);
                if r.is_err() {
                    self.index += 1;
                }
                r?
            }
        };
        if let Some(r) = &out {
            let t = r.t.unwrap_or(self.index as f64 * NOMINAL_PERIOD_S);
            self.pacer.wait(t);
            self.index += 1;
        }
        Ok(out)
    }

    fn name(&self) -> &str {
        &self.name
    }
}

/// What recording a source met on the way.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordSummary {
    /// Records written.
    pub records: usize,
    /// Records reported dropped by the source.
    pub dropped: u64,
    /// Corrupt records skipped.
    pub corrupt: usize,
    /// The first recoverable problem, as a message.
    pub first_problem: Option<String>,
}

/// Read a source to its end (or `limit` records), skipping dropped and corrupt records
/// and counting them; a failed source is an error.
pub fn record(
    source: &mut dyn GloveSource,
    limit: Option<usize>,
) -> Result<(GloveRecording, RecordSummary), SourceError> {
    let mut rec = GloveRecording::default();
    let mut sum = RecordSummary::default();
    while limit.map_or(true, |l| rec.rows.len() < l) {
        match source.next_record() {
            Ok(Some(r)) => rec.rows.push(r.to_row()),
            Ok(None) => break,
            Err(e) => {
                match &e {
                    SourceError::Dropped { count, .. } => sum.dropped += count,
                    SourceError::Corrupt { .. } => sum.corrupt += 1,
                    SourceError::Failed { .. } => return Err(e),
                }
                sum.first_problem.get_or_insert_with(|| e.to_string());
            }
        }
    }
    sum.records = rec.rows.len();
    Ok((rec, sum))
}

/// Record a source to a glove CSV file (`docs/formats.md`), written atomically: `t` when
/// the records have times, the 22 sensors, `pair` and `separation_mm` when present, every
/// number in shortest round-trip form. Replaying the file reproduces it byte for byte.
pub fn record_to_csv(
    source: &mut dyn GloveSource,
    path: &Path,
    limit: Option<usize>,
) -> Result<RecordSummary, crate::GloveError> {
    let (rec, sum) = record(source, limit)?;
    rec.write(path)?;
    Ok(sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use waldo_hand::{SENSOR_COUNT, SENSOR_NAMES};

    fn sample() -> GloveRecording {
        let mut rec = GloveRecording::default();
        for i in 0..30 {
            let mut r = GloveRow { t: Some(i as f64 / 100.0), ..Default::default() };
            for k in 0..SENSOR_COUNT {
                r.record.0[k] = ((i * 7 + k * 3) as f64).sin() / 3.0;
            }
            r.pair = if i % 3 == 0 { Some(Finger::Middle) } else { None };
            r.separation_mm = if i % 5 == 0 { Some(25.5) } else { None };
            rec.rows.push(r);
        }
        rec
    }

    #[test]
    fn replaying_a_file_reproduces_it_byte_for_byte() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        let b = dir.path().join("b.csv");
        sample().write(&a).unwrap();
        let mut src = ReplaySource::open(&a, Pacing::AsFastAsPossible).unwrap();
        let sum = record_to_csv(&mut src, &b, None).unwrap();
        assert_eq!(sum.records, 30);
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        // Also from memory, and without a `t` column.
        let mut no_t = sample();
        for r in &mut no_t.rows {
            r.t = None;
        }
        no_t.write(&a).unwrap();
        let mut src = ReplaySource::from_recording(GloveRecording::read(&a).unwrap(), "a", Pacing::AsFastAsPossible);
        record_to_csv(&mut src, &b, None).unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    }

    #[test]
    fn corrupt_rows_name_their_line_and_the_stream_goes_on() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        let text = sample().to_csv_string();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        lines[4] = lines[4].replacen(',', ",oops", 2); // line 5: a bad number
        lines[9] = lines[9].split(',').take(5).collect::<Vec<_>>().join(","); // line 10: too short
        std::fs::write(&a, lines.join("\n") + "\n").unwrap();
        let mut src = ReplaySource::open(&a, Pacing::AsFastAsPossible).unwrap();
        let mut errs = Vec::new();
        let mut n = 0;
        loop {
            match src.next_record() {
                Ok(Some(_)) => n += 1,
                Ok(None) => break,
                Err(e) => {
                    assert!(e.is_recoverable());
                    errs.push(e.to_string());
                }
            }
        }
        assert_eq!(n, 28);
        assert_eq!(errs.len(), 2, "{errs:?}");
        assert!(errs[0].contains("a.csv") && errs[0].contains("line 5") && errs[0].contains("oops"), "{}", errs[0]);
        assert!(errs[1].contains("line 10") && errs[1].contains("fields"), "{}", errs[1]);
        let mut src = ReplaySource::open(&a, Pacing::AsFastAsPossible).unwrap();
        let (_, sum) = record(&mut src, None).unwrap();
        assert_eq!((sum.records, sum.corrupt), (28, 2));
        assert!(sum.first_problem.unwrap().contains("line 5"));
        // A missing sensor column fails at once.
        std::fs::write(&a, "t,thumb_rotation\n0,1\n").unwrap();
        let e = ReplaySource::open(&a, Pacing::AsFastAsPossible).err().unwrap();
        assert!(!e.is_recoverable() && e.to_string().contains("thumb_mpj"), "{e}");
    }

    /// Every record of a replay, and the errors met on the way.
    fn replay_all(path: &Path) -> (usize, Vec<String>) {
        let mut src = ReplaySource::open(path, Pacing::AsFastAsPossible).unwrap();
        let (mut n, mut errs) = (0, Vec::new());
        loop {
            match src.next_record() {
                Ok(Some(_)) => n += 1,
                Ok(None) => break,
                Err(e) => {
                    assert!(e.is_recoverable(), "{e}");
                    errs.push(e.to_string());
                }
            }
        }
        (n, errs)
    }

    #[test]
    fn replay_lines_are_the_files_under_lf_crlf_and_cr() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.csv");
        let text = sample().to_csv_string();
        for eol in ["\n", "\r\n", "\r"] {
            let mut lines: Vec<String> = text.lines().take(8).map(String::from).collect();
            lines[3] = lines[3].replacen(',', ",oops", 2); // line 4: a bad number
            lines.insert(5, " \t ".into()); // line 6: blank
            lines[6].push(','); // line 7: a trailing empty field
            lines[7] = lines[7].split(',').take(5).collect::<Vec<_>>().join(","); // line 8: too short
            lines.push(String::new());
            lines.push("  ".into());
            std::fs::write(&a, lines.join(eol)).unwrap();
            let (n, errs) = replay_all(&a);
            assert_eq!(n, 5, "{eol:?}: {errs:?}");
            assert_eq!(errs.len(), 2, "{eol:?}: {errs:?}");
            assert!(errs[0].contains("line 4,") && errs[0].contains("oops"), "{eol:?}: {}", errs[0]);
            assert!(errs[1].contains("line 8,") && errs[1].contains("fields"), "{eol:?}: {}", errs[1]);
            // A value beyond the header's columns is still corrupt.
            let mut lines: Vec<String> = text.lines().take(4).map(String::from).collect();
            lines[2].push_str(",,1");
            std::fs::write(&a, lines.join(eol) + eol).unwrap();
            let (n, errs) = replay_all(&a);
            assert_eq!(n, 2, "{eol:?}");
            assert!(
                errs.len() == 1 && errs[0].contains("line 3,") && errs[0].contains("more than the header"),
                "{eol:?}: {errs:?}"
            );
        }
        // A header problem is named on the header's line, after a leading BOM too.
        std::fs::write(&a, format!("\u{feff}{}\r\n", SENSOR_NAMES[1..].join(","))).unwrap();
        let e = ReplaySource::open(&a, Pacing::AsFastAsPossible).err().unwrap().to_string();
        assert!(e.contains("line 1,") && e.contains("thumb_rotation"), "{e}");
    }

    #[test]
    fn recorded_pacing_waits_for_the_time_stamps() {
        let mut rec = sample();
        rec.rows.truncate(6); // 0 .. 0.05 s
        let mut src = ReplaySource::from_recording(rec, "mem", Pacing::Recorded { speed: 1.0 });
        let start = Instant::now();
        while src.next_record().unwrap().is_some() {}
        let took = start.elapsed().as_secs_f64();
        assert!(took >= 0.049, "{took}");
        let mut src = ReplaySource::from_recording(sample(), "mem", Pacing::AsFastAsPossible);
        let start = Instant::now();
        while src.next_record().unwrap().is_some() {}
        assert!(start.elapsed().as_secs_f64() < 0.05);
    }
}
