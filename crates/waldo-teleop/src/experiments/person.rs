//! The experiments with a person (`waldo teleop experiment NAME --glove SOURCE
//! --interactive`): the same protocols as on the simulated operators, run by a lab with
//! the hardware. The person wears the glove; the robot, the object and the cables are
//! simulated as in every run. The terminal tells the person what to do and asks for
//! each judgment; waldo never decides for them.
//!
//! A glove on a serial port runs the loops on the wall clock. A recording
//! (`file:REC.csv`) stands in for a person's hand, replayed from its start for every
//! trial on simulated time, with the answers still read from the terminal: a way to
//! rehearse a protocol, or to test it.
//!
//! Before the trials the person touches thumb to middle finger (the mapping's zero,
//! Sec. 5.1.1), or for the knob shows their roll (the roll mapping,
//! [`crate::mapping::Mapping::calibrate_roll`]); the records for each come from the
//! glove after the person presses Enter.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use waldo_device::SerialGlove;
use waldo_glove::{GloveSource, Pacing, ReplaySource, SourceError, TimedRecord};
use waldo_hand::{GloveRecord, HandModel, HandProfile};

use super::force::{best_span, ForceRow, SECONDS as FORCE_SECONDS, SPAN_S, TARGET_N};
use super::knob::{knob_setup, knob_world, Judge, KNOB_RADIUS_MM, LIMIT_S};
use super::size::{pairing_order, rows, SizeRow, GRASPS_PER_BLOCK, OTHERS_MM, REFERENCE_MM};
use super::stiffness::{StiffnessRow, FOAM_N_PER_M, PAIRS};
use super::timed::{order, summarise, SubjectRuns, TimedSummary};
use super::{chooser, coin};
use crate::error::TeleopError;
use crate::impedance::STIFFNESS_N_PER_M;
use crate::log::LogRow;
use crate::loops::{run, RunOptions};
use crate::mapping::{Mapping, MappingKind};
use crate::object::ObjectSpec;
use crate::servo::Setup;
use crate::session::{set_zero_from, GloveChoice, LINE_Y_MM};

/// How long the person has for each grasp of a block, and for each press (s).
pub const GRASP_S: f64 = 8.0;
pub const PRESS_S: f64 = 14.0;
/// Records averaged for the zero and for each end of the roll.
const SHOW_RECORDS: usize = 50;

/// Where the person reads what to do and answers.
pub trait Terminal {
    /// Tell the person something.
    fn say(&mut self, text: &str) -> Result<(), TeleopError>;
    /// Ask, and return the answer's line (without its end); an error when the input has
    /// ended.
    fn ask(&mut self, question: &str) -> Result<String, TeleopError>;
}

/// The person's side of a lab: the glove, their calibrated hand, the terminal.
pub struct Lab<'a> {
    glove: GloveChoice,
    hand: HandProfile,
    term: &'a mut dyn Terminal,
    /// A serial glove stays open from trial to trial.
    serial: Option<SerialGlove>,
    /// A recording, read whole (a bad row is an error naming its line and column), and
    /// its records for what the person shows, read on from one showing to the next
    /// (each trial replays the recording from its start).
    recording: Option<waldo_hand::GloveRecording>,
    shown: Option<ReplaySource>,
}

/// A glove source that ends when the experimenter ends the trial.
struct Stoppable<'s> {
    inner: &'s mut (dyn GloveSource + Send),
    stop: Arc<AtomicBool>,
}

impl GloveSource for Stoppable<'_> {
    fn next_record(&mut self) -> Result<Option<TimedRecord>, SourceError> {
        if self.stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
        self.inner.next_record()
    }
    fn name(&self) -> &str {
        self.inner.name()
    }
}

impl<'a> Lab<'a> {
    /// A lab for a person on `glove` (a recording or a serial glove, not the simulated
    /// wearer) with their calibrated `hand`.
    pub fn new(
        glove: GloveChoice,
        hand: HandProfile,
        reconnect: Duration,
        term: &'a mut dyn Terminal,
    ) -> Result<Self, TeleopError> {
        let recording = match &glove {
            GloveChoice::File(p) => Some(waldo_hand::GloveRecording::read(p)?),
            _ => None,
        };
        let serial = match &glove {
            GloveChoice::Sim { .. } => {
                return Err(TeleopError::Options(
                    "--interactive is for a person: give their glove as --glove serial:PATH or file:REC.csv".into(),
                ))
            }
            GloveChoice::File(_) => None,
            GloveChoice::Serial(spec) => Some(SerialGlove::open_reconnecting(spec, reconnect)?),
        };
        Ok(Lab { glove, hand, term, serial, recording, shown: None })
    }

    fn realtime(&self) -> bool {
        self.serial.is_some()
    }

    /// The glove for the next trial: the serial glove, or the recording from its start.
    fn with_source<T>(
        &mut self,
        f: impl FnOnce(&mut (dyn GloveSource + Send), &mut dyn Terminal) -> Result<T, TeleopError>,
    ) -> Result<T, TeleopError> {
        match (&self.glove, self.serial.as_mut()) {
            (_, Some(s)) => f(s, self.term),
            (GloveChoice::File(p), None) => {
                let rec = self.recording.clone().expect("a recording is read with its lab");
                let mut r = ReplaySource::from_recording(rec, &p.display().to_string(), Pacing::AsFastAsPossible);
                f(&mut r, self.term)
            }
            _ => unreachable!("a lab has a recording or a serial glove"),
        }
    }

    /// A serial glove's records queued while the person read and answered are old:
    /// drop them, so that what follows starts from the hand as it is now.
    fn drain(&mut self) {
        if let Some(s) = self.serial.as_mut() {
            while s.poll().is_some() {}
        }
    }

    /// `n` records from the glove once the person has done `what` and pressed Enter.
    fn show(&mut self, what: &str) -> Result<Vec<GloveRecord>, TeleopError> {
        self.term.ask(&format!("{what}, and press Enter"))?;
        self.drain();
        let name = self.glove_name();
        let mut out = Vec::with_capacity(SHOW_RECORDS);
        let src: &mut dyn GloveSource = match (&self.glove, self.serial.as_mut()) {
            (_, Some(s)) => s,
            (GloveChoice::File(p), None) => match &mut self.shown {
                Some(r) => r,
                none => {
                    let rec = self.recording.clone().expect("a recording is read with its lab");
                    none.insert(ReplaySource::from_recording(rec, &p.display().to_string(), Pacing::AsFastAsPossible))
                }
            },
            _ => unreachable!("a lab has a recording or a serial glove"),
        };
        while out.len() < SHOW_RECORDS {
            match src.next_record()? {
                Some(r) => out.push(r.record),
                None => break,
            }
        }
        if out.is_empty() {
            return Err(TeleopError::Options(format!(
                "{name}: no glove records (the glove sent none, or the recording has ended)"
            )));
        }
        Ok(out)
    }

    fn glove_name(&self) -> String {
        match &self.glove {
            GloveChoice::File(p) => p.display().to_string(),
            GloveChoice::Serial(s) => format!("{s:?}"),
            GloveChoice::Sim { .. } => "the simulated wearer".into(),
        }
    }

    /// One trial on the loops: the person drives the robot on `object` for `seconds`
    /// (or until `sink` asks to stop), each row to `sink`.
    fn trial(
        &mut self,
        object: ObjectSpec,
        feedback: bool,
        mapping: &Mapping,
        seconds: f64,
        sink: &mut (dyn FnMut(&LogRow, &AtomicBool) + Send),
    ) -> Result<(), TeleopError> {
        self.trial_on(&Setup::dexter(Some(object), STIFFNESS_N_PER_M, feedback), mapping, seconds, sink)
    }

    /// [`Lab::trial`] on a set-up of its own (the knob's, with its inertia).
    fn trial_on(
        &mut self,
        setup: &Setup,
        mapping: &Mapping,
        seconds: f64,
        sink: &mut (dyn FnMut(&LogRow, &AtomicBool) + Send),
    ) -> Result<(), TeleopError> {
        let opts = RunOptions { seconds, realtime: self.realtime(), end_with_source: true, ..RunOptions::default() };
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        self.drain();
        self.with_source(|inner, _| {
            let mut src = Stoppable { inner, stop };
            run(setup, mapping, &mut src, None, &opts, &mut |r| sink(r, &flag))?;
            Ok(())
        })
    }

    /// The distance mapping with the person's zero (thumb touching the middle finger).
    fn distance_mapping(&mut self, kind: MappingKind, wall_x: f64) -> Result<Mapping, TeleopError> {
        let setup = Setup::dexter(None, STIFFNESS_N_PER_M, true);
        let mut m = Mapping::new(HandModel::new(self.hand), setup.tip_radius(), 0.0, LINE_Y_MM);
        m.kind = kind;
        m.wall_x = wall_x;
        m.fit_reach(&setup.robot.model);
        let touch = self.show("Touch your thumb to your middle finger and hold it")?;
        set_zero_from(&mut m, &touch);
        Ok(m)
    }

    /// Ask until the answer is 1 or 2.
    fn one_or_two(&mut self, question: &str) -> Result<usize, TeleopError> {
        for _ in 0..5 {
            match self.term.ask(&format!("{question} [1/2]"))?.trim() {
                "1" => return Ok(0),
                "2" => return Ok(1),
                _ => self.term.say("Please answer 1 or 2.")?,
            }
        }
        Err(TeleopError::Options("no answer of 1 or 2 after five questions".into()))
    }
}

/// Size discrimination (Sec. 5.1.2.1) with a person: the simulated operators' protocol
/// (each difference twice, the first round from the largest down, the second shuffled,
/// which block first by a coin), each block grasped [`GRASPS_PER_BLOCK`] times, the
/// person naming the larger block.
pub fn size(lab: &mut Lab, seed: u64) -> Result<Vec<SizeRow>, TeleopError> {
    let mapping = lab.distance_mapping(MappingKind::Distance, 0.0)?;
    let mut rng = chooser(seed);
    let order = pairing_order(&mut rng);
    let (mut correct, mut trials) = ([0usize; 5], [0usize; 5]);
    for (n, &i) in order.iter().enumerate() {
        let big_first = coin(&mut rng);
        let sizes = if big_first { [OTHERS_MM[i], REFERENCE_MM] } else { [REFERENCE_MM, OTHERS_MM[i]] };
        lab.term.say(&format!("Pair {} of {}.", n + 1, order.len()))?;
        for (b, w) in sizes.iter().enumerate() {
            for g in 0..GRASPS_PER_BLOCK {
                lab.term.say(&format!(
                    "Block {}: grasp it and let go ({:.0} s, grasp {} of {}).",
                    b + 1,
                    GRASP_S,
                    g + 1,
                    GRASPS_PER_BLOCK
                ))?;
                lab.trial(ObjectSpec::rigid_block(*w), true, &mapping, GRASP_S, &mut |_, _| {})?;
            }
        }
        let says = lab.one_or_two("Which block was larger?")?;
        trials[i] += 1;
        if (says == 0) == big_first {
            correct[i] += 1;
        }
    }
    Ok(rows(&correct, &trials))
}

/// Force regulation (Sec. 5.1.2.2) with a person: 2.5 N held on the acrylic block for
/// 20 s, with feedback and without, the monitor's force on the terminal; the thesis's
/// statistic over the best five-second span.
pub fn force(lab: &mut Lab) -> Result<Vec<ForceRow>, TeleopError> {
    let mapping = lab.distance_mapping(MappingKind::Distance, 0.0)?;
    let mut out = Vec::new();
    for feedback in [true, false] {
        let state = if feedback { "on" } else { "off" };
        lab.term.ask(&format!(
            "Force feedback {state}: squeeze the block to {TARGET_N} N and hold it as steadily as you can for {FORCE_SECONDS:.0} s; press Enter to start"
        ))?;
        let mut rows = Vec::new();
        lab.trial(ObjectSpec::rigid_block(75.0), feedback, &mapping, FORCE_SECONDS, &mut |r, _| rows.push(*r))?;
        let (sd, mean) = best_span(&rows, (SPAN_S * 1000.0) as usize);
        lab.term.say(&format!("Best {SPAN_S:.0} s: {mean:.2} N, standard deviation {sd:.3} N."))?;
        out.push(ForceRow {
            feedback,
            operators: 1,
            best_sd_n: sd,
            mean_best_sd_n: sd,
            mean_offset_n: (mean - TARGET_N).abs(),
        });
    }
    Ok(out)
}

/// Stiffness discrimination (Sec. 5.1.2.3) with a person: the middle finger presses the
/// acrylic block and the 150 N/m foam against a wall ([`PAIRS`] pairs, the order by a
/// coin); the person names the softer.
pub fn stiffness(lab: &mut Lab, seed: u64) -> Result<StiffnessRow, TeleopError> {
    let place = |mut o: ObjectSpec| {
        o.against_wall = true;
        o.position_mm = Some([-7.5, LINE_Y_MM]);
        o
    };
    let objects = [place(ObjectSpec::rigid_block(75.0)), place(ObjectSpec::soft_block(75.0, FOAM_N_PER_M))];
    let wall_x = -7.5 - 75.0 / 2.0;
    let mapping = lab.distance_mapping(MappingKind::Single, wall_x)?;
    let mut rng = chooser(seed ^ 0x57);
    let (mut trials, mut correct) = (0, 0);
    for n in 0..PAIRS {
        let rigid_first = coin(&mut rng);
        let slots = if rigid_first { [0, 1] } else { [1, 0] };
        lab.term.say(&format!("Pair {} of {PAIRS}.", n + 1))?;
        for (slot, &o) in slots.iter().enumerate() {
            lab.term
                .say(&format!("Object {}: press it with your middle finger and let go ({PRESS_S:.0} s).", slot + 1))?;
            lab.trial(objects[o], true, &mapping, PRESS_S, &mut |_, _| {})?;
        }
        let softer = lab.one_or_two("Which object was softer?")?;
        trials += 1;
        // The foam is the softer: second when the acrylic came first.
        if (softer == 1) == rigid_first {
            correct += 1;
        }
    }
    Ok(StiffnessRow { operators: 1, trials, correct, success_rate: correct as f64 / trials.max(1) as f64 })
}

/// Knob turning (Sec. 5.2.4.2) with a person: the roll shown, then twelve trials in
/// the pattern AAAA-BBBB-AA-BB (A by a coin), each until the knob has turned a full
/// turn clockwise, it is knocked out of its supports, or [`LIMIT_S`] has passed.
pub fn knob(lab: &mut Lab, seed: u64) -> Result<(Vec<SubjectRuns>, TimedSummary), TeleopError> {
    let (setup, mut mapping) = knob_setup(true, lab.hand);
    let touch = lab.show("Touch your thumb to your index finger and hold it")?;
    let minus = lab.show(
        "Hold thumb and index as if around a 50 mm knob, and roll them one way as far as is comfortable: the index drawn back, the thumb forward",
    )?;
    let plus = lab.show("Now roll them the other way: the index reaching out, the thumb drawn back")?;
    mapping.calibrate_roll(2.0 * KNOB_RADIUS_MM, &touch, &minus, &plus, &setup.robot.model).ok_or_else(|| {
        TeleopError::Options("the two ends of the roll do not differ under the calibrated hand: roll further".into())
    })?;
    let first_on = coin(&mut chooser(seed));
    let mut trials = Vec::with_capacity(super::timed::TRIALS);
    for (n, on) in order(first_on).into_iter().enumerate() {
        let state = if on { "on" } else { "off" };
        lab.term.ask(&format!(
            "Trial {} of {}, force feedback {state}: turn the knob a full turn clockwise; press Enter to start",
            n + 1,
            super::timed::TRIALS
        ))?;
        let mut judge = Judge::default();
        let dt = setup.dt;
        let trial_setup = knob_world(on);
        lab.trial_on(&trial_setup, &mapping, LIMIT_S, &mut |r, stop| {
            if judge.see(r, dt) {
                stop.store(true, Ordering::Relaxed);
            }
        })?;
        let t = judge.outcome(on);
        lab.term.say(&match (&t.seconds, &t.failure) {
            (Some(s), _) => format!("Done in {s:.1} s."),
            (None, Some(f)) => format!("Not done: {f}."),
            _ => String::new(),
        })?;
        trials.push(t);
    }
    let subjects = vec![SubjectRuns::new(0, first_on, trials)];
    let summary = summarise(&subjects, &mut chooser(seed ^ 0xb007));
    Ok((subjects, summary))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A terminal that answers from a script and keeps what it was told.
    struct Script {
        answers: Vec<String>,
        said: Vec<String>,
    }

    impl Terminal for Script {
        fn say(&mut self, text: &str) -> Result<(), TeleopError> {
            self.said.push(text.into());
            Ok(())
        }
        fn ask(&mut self, question: &str) -> Result<String, TeleopError> {
            self.said.push(question.into());
            if self.answers.is_empty() {
                return Err(TeleopError::Options("the input ended".into()));
            }
            Ok(self.answers.remove(0))
        }
    }

    /// A recording of the simulated wearer squeezing and opening, `seconds` long, in
    /// `dir`; and the wearer's calibrated hand.
    fn recording(dir: &std::path::Path, seconds: f64) -> (GloveChoice, HandProfile) {
        use crate::operator::{Behaviour, Feel, Operator, OperatorSource};
        let op = Operator::new(3, Behaviour::Squeeze { target_n: 2.0, hold_s: 0.5 }, true).unwrap();
        let hand = op.calibrated_hand(3).unwrap();
        let mut src = OperatorSource::new(op, Arc::new(Feel::default()), 100.0, 3, false);
        let mut rows = Vec::new();
        while let Some(r) = src.next_record().unwrap() {
            if r.t.unwrap_or(0.0) > seconds {
                break;
            }
            rows.push(waldo_hand::GloveRow { t: r.t, pair: None, separation_mm: None, record: r.record, line: 0 });
        }
        let path = dir.join("person.csv");
        waldo_hand::GloveRecording { rows }.write(&path).unwrap();
        (GloveChoice::File(path), hand)
    }

    /// The stiffness protocol with a recording for the hand and scripted answers: the
    /// person is asked for the zero, then each pair; each answer is scored against the
    /// order the coin chose, re-asked when it is neither 1 nor 2, and the run fails
    /// cleanly when the answers end.
    #[test]
    fn stiffness_with_a_person_scores_their_answers() {
        let dir = tempfile::tempdir().unwrap();
        let (glove, hand) = recording(dir.path(), 2.0);
        // The foam comes second when the acrylic comes first.
        let mut rng = chooser(5 ^ 0x57);
        let truth: Vec<&str> = (0..PAIRS).map(|_| if coin(&mut rng) { "2" } else { "1" }).collect();
        let mut answers = vec![String::new(), truth[0].into(), "3".into(), truth[1].into()];
        answers.extend(truth[2..].iter().map(|a| if *a == "1" { "2".to_string() } else { "1".to_string() }));
        let mut term = Script { answers, said: vec![] };
        let r = stiffness(&mut Lab::new(glove.clone(), hand, Duration::from_secs(1), &mut term).unwrap(), 5).unwrap();
        assert_eq!((r.trials, r.correct), (PAIRS, 2), "{:?}", term.said);
        assert!(term.said[0].contains("middle finger"), "{:?}", term.said);
        assert!(term.said.iter().any(|s| s.contains("answer 1 or 2")));
        let mut short = Script { answers: vec![String::new(), "1".into()], said: vec![] };
        let e = stiffness(&mut Lab::new(glove, hand, Duration::from_secs(1), &mut short).unwrap(), 5).unwrap_err();
        assert!(e.to_string().contains("input ended"), "{e}");
    }

    /// A recording of the simulated operator showing the roll (touching, then each end)
    /// and then closing on nothing for a second; and their calibrated hand.
    fn roll_recording(dir: &std::path::Path) -> (GloveChoice, HandProfile) {
        use crate::operator::{Behaviour, Feel, Operator, OperatorSource};
        let op = Operator::new(4, Behaviour::Roll { target_n: 2.0, turn_rad: std::f64::consts::TAU }, true).unwrap();
        let hand = op.calibrated_hand(4).unwrap();
        let mut src = OperatorSource::new(op, Arc::new(Feel::default()), 100.0, 4, false);
        let mut records = src.touching_records(SHOW_RECORDS);
        let [minus, plus] = src.roll_end_records(SHOW_RECORDS);
        records.extend(minus);
        records.extend(plus);
        while records.len() < 3 * SHOW_RECORDS + 100 {
            records.push(src.next_record().unwrap().unwrap().record);
        }
        let rows = records
            .into_iter()
            .enumerate()
            .map(|(k, record)| waldo_hand::GloveRow {
                t: Some(k as f64 / 100.0),
                pair: None,
                separation_mm: None,
                record,
                line: 0,
            })
            .collect();
        let path = dir.join("roll.csv");
        waldo_hand::GloveRecording { rows }.write(&path).unwrap();
        (GloveChoice::File(path), hand)
    }

    /// Knob turning with a recording that never turns the knob: the roll is shown and
    /// calibrated, then twelve trials in the pattern, each stopped short when the
    /// recording ends, no ratio.
    #[test]
    fn knob_with_a_person_times_twelve_trials() {
        let dir = tempfile::tempdir().unwrap();
        let (glove, hand) = roll_recording(dir.path());
        let mut term = Script { answers: vec![String::new(); 15], said: vec![] };
        let (subjects, summary) =
            knob(&mut Lab::new(glove, hand, Duration::from_secs(1), &mut term).unwrap(), 2).unwrap();
        let s = &subjects[0];
        assert_eq!(s.trials.len(), 12);
        assert_eq!(s.trials.iter().map(|t| t.feedback).collect::<Vec<_>>(), order(s.first_feedback));
        // The person is told each trial's condition, and it is the one the trial ran in.
        let told: Vec<bool> =
            term.said.iter().filter(|l| l.starts_with("Trial ")).map(|l| l.contains("force feedback on")).collect();
        assert_eq!(told, s.trials.iter().map(|t| t.feedback).collect::<Vec<_>>(), "{:?}", term.said);
        assert!(s.trials.iter().all(|t| t.failure.as_deref().is_some_and(|f| f.starts_with("stopped at"))), "{s:?}");
        assert_eq!((summary.failures_on, summary.failures_off, summary.mean_ratio), (6, 6, None));
    }

    #[test]
    fn the_simulated_wearer_is_not_a_person() {
        let mut t = Script { answers: vec![], said: vec![] };
        let e = Lab::new(GloveChoice::Sim { seed: 1 }, HandProfile::default(), Duration::from_secs(1), &mut t)
            .err()
            .expect("refused");
        assert!(e.to_string().contains("--interactive"), "{e}");
    }
}
