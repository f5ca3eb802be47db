//! `waldo`: the command line. Thin by design: it parses arguments, calls a library
//! function, and prints. Every command exits 0 on success; on failure the last line on
//! stderr is a one-line error. With `--json` a command prints one JSON document on
//! stdout and nothing else there.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd;
mod output;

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
    /// The live 3D view of a demo folder, and its static plots.
    View(cmd::view::ViewArgs),
    /// Turn a demonstrated object motion into a robot program (Ch. 7).
    Plan(cmd::plan::PlanArgs),
    /// Run a robot program in simulation and compare the object motion.
    Execute(cmd::plan::ExecuteArgs),
    /// Fit a hand profile to a calibration recording (Sec. 4.2).
    Calibrate(cmd::calibrate::CalibrateArgs),
    /// Calculated vs known thumb-finger separation of a rod recording (Figure 4-2).
    Separation(cmd::calibrate::SeparationArgs),
    /// The object motion a glove recording intends, on a virtual object (Ch. 6).
    Track(cmd::track::TrackArgs),
    /// A complete simulated data set: true hand, recordings, demonstrations with truth.
    Simulate(cmd::simulate::SimulateArgs),
    // New subcommands go here.
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand) {
                let _ = e.print();
                return if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    ExitCode::from(2)
                } else {
                    ExitCode::SUCCESS
                };
            }
            // clap's own message, folded to one line.
            let text = e.render().to_string();
            let first = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("error: bad arguments");
            eprintln!("{}", first.trim());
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
        Command::Separation(a) => cmd::calibrate::separation(a),
        Command::Track(a) => cmd::track::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        // New subcommand dispatch goes here.
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", output::one_line(&e));
            ExitCode::FAILURE
        }
    }
}
