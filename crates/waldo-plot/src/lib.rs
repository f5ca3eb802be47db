//! # waldo-plot
//!
//! Static plots of every waldo stage as small, self-contained SVG files, with no
//! plotting dependency: axes with "nice" ticks (1, 2, 2.5, 5 × 10ᵏ), labels, legends,
//! and line, point (with error bars) and grouped bar series ([`Figure`], [`Panel`],
//! [`Series`]). Non-finite data points are skipped (a line breaks there); empty data
//! gives an empty, labelled panel; drawing never fails. [`Svg::write`] writes atomically.
//!
//! The figures of the thesis, from plain data ([`stages`]):
//!
//! | function | shows | thesis |
//! |---|---|---|
//! | [`calibration_plot`] | closure per pose; parameter deviations in units of ρ | 4.2, App. B |
//! | [`separation_plot`] | calculated vs actual separation, error bars, fit through 0 | Figure 4-2 |
//! | [`trajectory_plot`] | tracked vs true object centre and rotation per axis | Figure 6-7 |
//! | [`robot_reproduction_plot`] | robot fingertip paths; demonstrated vs executed motion | 7 |
//!
//! ```
//! use waldo_plot::{trajectory_plot, PoseSample};
//! let truth: Vec<PoseSample> = (0..50)
//!     .map(|i| PoseSample::new(i as f64 * 0.1, [60.0 + i as f64 * 0.2, 45.0, -10.0], [1.0, 0.0, 0.0, 0.0]))
//!     .collect();
//! let svg = trajectory_plot("object trajectory", &truth, &truth);
//! assert!(svg.as_str().starts_with("<?xml"));
//! ```

pub mod axis;
pub mod error;
pub mod figure;
pub mod stages;
pub mod svg;

pub use error::PlotError;
pub use figure::{Figure, LegendAt, Panel, Reference, Series, Style, PALETTE};
pub use stages::{
    calibration_plot, robot_reproduction_plot, separation_plot, trajectory_plot, Channel, ClosureRow, Deviations,
    FingerPath, PoseSample, RodPoint, SeparationSeries,
};
pub use svg::Svg;
