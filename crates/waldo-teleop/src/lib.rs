//! # waldo-teleop
//!
//! Telemanipulation with force feedback (thesis Ch. 5): the person's glove drives the
//! two-fingered robot Dexter (or the Ch. 3 robot's three-joint fingers), whose fingertip
//! forces come back to the person's thumb and
//! middle finger through the CyberGrasp's cables; and the experiments of Sec. 5.1.2 that
//! measure what that feedback is worth, on simulated operators.
//!
//! One stage per module, each a set of free functions over an immutable model and a
//! mutable state, as in Pinocchio and MuJoCo:
//!
//! - [`robot`]: the robots' dynamics (Dexter, Sec. 5.2.2.1, and the Ch. 3 robot) over
//!   `waldo-robot`'s planar kinematics;
//! - [`impedance`]: the impedance law, 525 N/m, critically damped in the fingertip's
//!   operational-space inertia, its kinematics refreshed at 200 Hz, a third joint held
//!   in the tip's null space;
//! - [`object`]: rigid and soft blocks and the knob cylinder, contact with friction;
//! - [`sensors`]: encoders and the two-axis fingertip force sensors;
//! - [`cybergrasp`]: the cable: unipolar, ≤ 12 N, 20 Hz resonance, 40 Hz cut-off,
//!   capstan friction in the sheath (Figure 5-1);
//! - [`mapping`]: thumb–middle distance → fingertip surface distance (Sec. 5.1.1), and
//!   the roll mapping of thumb and index for knob turning (Sec. 5.2.4.2);
//! - [`operator`]: the simulated person who feels the cables and acts on what they feel;
//! - [`rolling`]: that person's thumb–index rolling postures, from the true hand's IK;
//! - [`scara`]: the Adept arm that carries Dexter, its speed and acceleration limits
//!   and the lag they cause (Sec. 5.2.2.2);
//! - [`servo`]: the 1 kHz tick in named stages, allocating nothing;
//! - [`loops`]: the loops on simulated time or as real-time threads, and the watchdog;
//! - [`session`]: a run set up from the command line's choices;
//! - [`log`]: the servo log's CSV row;
//! - [`experiments`]: size, force and stiffness discrimination (Sec. 5.1.2), knob
//!   turning and block stacking with their timed protocol (Sec. 5.2.4), and the same
//!   with a person at the terminal.
//!
//! Units: mm, rad, N, s; positions in the robot's base frame.

pub mod cybergrasp;
pub mod error;
pub mod experiments;
pub mod impedance;
pub mod log;
pub mod loops;
pub mod mapping;
pub mod object;
pub mod operator;
pub mod robot;
pub mod rolling;
pub mod scara;
pub mod sensors;
pub mod servo;
pub mod session;
pub mod stats;

pub use error::TeleopError;
pub use loops::{run, Report, RunOptions};
pub use object::{ObjectSpec, Shape};
pub use session::{GloveChoice, Session, SessionOptions};
