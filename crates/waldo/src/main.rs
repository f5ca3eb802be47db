//! `waldo`: the command line. Thin by design: it parses arguments, calls a library
//! function, and prints. Every command exits 0 on success; on failure the last line on
//! stderr is a one-line error. With `--json` a command prints one JSON document on
//! stdout and nothing else there.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[macro_use]
mod output;
mod cmd;

/// Program a dexterous robot hand by demonstration.
#[derive(Parser)]
#[command(name = "waldo", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fingertip points of every row of a glove recording.
    Tips(cmd::hand::TipsArgs),
    /// Joint angles that put a finger's tip at a point (Sec. 4.3).
    Ik(cmd::hand::IkArgs),
    /// Inspect hand profiles.
    #[command(subcommand)]
    Hand(cmd::hand::HandCommand),
    /// The whole path on the simulated glove wearer.
    Demo(cmd::demo::DemoArgs),
    /// The live 3D view of a demo folder or of a URDF hand playing a joint trajectory, and the static plots.
    View(cmd::view::ViewArgs),
    /// Turn a demonstrated object motion into a robot program (Ch. 7).
    Plan(cmd::plan::PlanArgs),
    /// Run a robot program in simulation and compare the object motion.
    Execute(cmd::plan::ExecuteArgs),
    /// Fit a hand profile to a calibration recording (Sec. 4.2).
    Calibrate(cmd::calibrate::CalibrateArgs),
    /// Bring a calibrated hand to a later session of the glove from two flat-hand recordings.
    Rezero(cmd::rezero::RezeroArgs),
    /// Calculated vs known thumb-finger separation of a rod recording (Figure 4-2).
    Separation(cmd::calibrate::SeparationArgs),
    /// The object motion a glove recording intends, on a virtual object (Ch. 6).
    Track(cmd::track::TrackArgs),
    /// A complete simulated data set: true hand, recordings, demonstrations with truth.
    Simulate(cmd::simulate::SimulateArgs),
    /// Human hand motion onto a URDF robot hand (dex-retargeting's configs).
    Retarget(cmd::retarget::RetargetArgs),
    /// Inspect robot hands described by URDF files.
    #[command(subcommand)]
    Robot(cmd::robot::RobotCommand),
    /// Force closure and the Ferrari–Canny quality of a grasp.
    Grasp(cmd::grasp::GraspArgs),
    /// A robot program as an MCAP recording for ROS 2.
    Export(cmd::export::ExportArgs),
    /// The Ch. 3 hand explores a simulated planar object: outline, ridges, phases.
    Explore(cmd::explore::ExploreArgs),
    /// Record a CyberGlove on a serial port to a glove CSV (docs/devices.md).
    Record(cmd::record::RecordArgs),
    /// Telemanipulation with force feedback: the glove drives Dexter, its forces come back
    /// through the CyberGrasp (thesis Ch. 5); `teleop experiment` runs its experiments.
    Teleop(cmd::teleop::TeleopArgs),
    /// Hand keypoints (MediaPipe, OpenXR) fitted by the hand model into a
    /// glove-equivalent recording and its hand profile (docs/keypoints.md).
    #[command(subcommand)]
    Keypoints(cmd::keypoints::KeypointsCommand),
    /// Many recordings through calibrate → track → plan on every core, from a manifest
    /// (docs/commands.md); one outcome per item, failures reported per item.
    Batch(cmd::batch::BatchArgs),
    // New subcommands go here.
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            errln!("{}", usage_error_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Tips(a) => cmd::hand::tips(a),
        Command::Ik(a) => cmd::hand::ik(a),
        Command::Hand(c) => cmd::hand::hand(c),
        Command::Demo(a) => cmd::demo::run(a),
        Command::View(a) => cmd::view::run(a),
        Command::Plan(a) => cmd::plan::run_plan(a),
        Command::Execute(a) => cmd::plan::run_execute(a),
        Command::Calibrate(a) => cmd::calibrate::calibrate(a),
        Command::Rezero(a) => cmd::rezero::run(a),
        Command::Separation(a) => cmd::calibrate::separation(a),
        Command::Track(a) => cmd::track::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Robot(c) => cmd::robot::robot(c),
        Command::Retarget(a) => cmd::retarget::run(a),
        Command::Grasp(a) => cmd::grasp::run(a),
        Command::Export(a) => cmd::export::run(a),
        Command::Explore(a) => cmd::explore::run(a),
        Command::Record(a) => cmd::record::run(a),
        Command::Teleop(a) => cmd::teleop::run(a),
        Command::Keypoints(c) => cmd::keypoints::keypoints(c),
        Command::Batch(a) => cmd::batch::run(a),
        // New subcommand dispatch goes here.
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of standard output went away: the command has nothing left to do.
        Err(e) if output::is_closed_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            errln!("{}", output::one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// clap's message folded to one line: its first paragraph (the error and what it lists,
/// such as the missing arguments), without the usage and help hints after it.
fn usage_error_line(text: &str) -> String {
    let words: Vec<&str> = text
        .lines()
        .skip_while(|l| l.trim().is_empty())
        .take_while(|l| !l.trim().is_empty())
        .flat_map(str::split_whitespace)
        .collect();
    if words.is_empty() {
        "error: bad arguments".into()
    } else {
        words.join(" ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_usage_error_keeps_what_it_lists() {
        let text = "error: the following required arguments were not provided:\n  --out <OUT>\n  --scene <SCENE>\n\nUsage: waldo track --scene <SCENE> --out <OUT> <RECORDING>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            usage_error_line(text),
            "error: the following required arguments were not provided: --out <OUT> --scene <SCENE>"
        );
        assert_eq!(
            usage_error_line("error: unexpected argument '--x' found\n\n  tip: ...\n"),
            "error: unexpected argument '--x' found"
        );
        assert_eq!(usage_error_line("\n\n"), "error: bad arguments");
    }

    #[test]
    fn a_missing_argument_is_named() {
        let e =
            Cli::try_parse_from(["waldo", "track", "demo.csv", "--scene", "s.json"]).err().expect("--out is required");
        let line = usage_error_line(&e.render().to_string());
        assert!(line.starts_with("error: ") && line.contains("--out") && !line.contains('\n'), "{line}");
    }
}
