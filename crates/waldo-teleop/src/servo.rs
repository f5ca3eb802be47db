//! The servo tick (1 kHz, Sec. 5.1.1, 5.2.3): one call, in named stages over the setup
//! (immutable) and the servo data (reused), allocating nothing.
//!
//! | stage | in ⇒ out |
//! |---|---|
//! | [`measure`] | true joints ⇒ encoder joints, fingertips, filtered tip velocities |
//! | impedance | command, fingertips, 200 Hz kinematics ⇒ motor torques |
//! | [`simulate`] | torques, object ⇒ true joints, object, contact forces (substeps) |
//! | sensors | contact forces ⇒ the two-axis fingertip readings |
//! | haptics | readings ⇒ render commands ⇒ the cables' delivered tensions |
//!
//! A safe hold replaces the command with the fingertips' positions when it began and
//! renders nothing; when it ends, the command returns to the person's over
//! [`RELEASE_TICKS`], so the fingertips do not jump to where the hand has gone meanwhile.

use nalgebra::{Point2, SVector, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::cybergrasp::{CableModel, CableState};
use crate::impedance::{kinematics, torque, Gains, Kinematics, Posture};
use crate::log::LogRow;
use crate::mapping::Command;
use crate::object::{contact_step, ContactModel, ObjectSpec, ObjectState};
use crate::robot::{jacobian, step_finger, tip, Robot, RobotState};
use crate::sensors::{read_encoder, read_force, ForceSensorModel};

/// Ticks over which the command returns from a safe hold to the person's (0.2 s).
pub const RELEASE_TICKS: u32 = 200;

/// Everything the servo reads and never changes; `N` joints per finger.
#[derive(Debug, Clone)]
pub struct Setup<const N: usize = 2> {
    pub robot: Robot<N>,
    pub gains: Gains,
    pub object: Option<ObjectSpec>,
    pub contact: ContactModel,
    pub sensor: ForceSensorModel,
    pub cable: CableModel,
    pub feedback: bool,
    /// Servo period (s) and plant substeps per tick.
    pub dt: f64,
    pub substeps: usize,
    /// Cut-off of the tip velocity filter (Hz).
    pub velocity_hz: f64,
}

impl Setup<2> {
    /// Dexter at 1 kHz with the thesis's stiffness and cable.
    pub fn dexter(object: Option<ObjectSpec>, stiffness_n_per_m: f64, feedback: bool) -> Self {
        Setup::new(Robot::dexter(), object, stiffness_n_per_m, feedback)
    }
}

impl<const N: usize> Setup<N> {
    /// `robot` at 1 kHz with the thesis's stiffness and cable.
    pub fn new(robot: Robot<N>, object: Option<ObjectSpec>, stiffness_n_per_m: f64, feedback: bool) -> Self {
        let dt = 1e-3;
        Setup {
            robot,
            gains: Gains::new(stiffness_n_per_m),
            object,
            contact: ContactModel::default(),
            sensor: ForceSensorModel::default(),
            cable: CableModel::new(dt),
            feedback,
            dt,
            substeps: 10,
            velocity_hz: 50.0,
        }
    }

    /// The fingertip radius (mm).
    pub fn tip_radius(&self) -> f64 {
        self.robot.finger(0).tip_radius
    }
}

/// The servo's state, reused tick after tick.
#[derive(Debug, Clone)]
pub struct ServoData<const N: usize = 2> {
    /// The simulator's truth: the robot and the object.
    pub truth: RobotState<N>,
    pub object: ObjectState,
    /// The last contact force on each fingertip (truth, N).
    pub contact: [Vector2<f64>; 2],
    /// The controller's view: encoder joints, fingertips, filtered tip and joint
    /// velocities.
    pub q: [SVector<f64, N>; 2],
    pub x: [Point2<f64>; 2],
    pub xd: [Vector2<f64>; 2],
    pub qd: [SVector<f64, N>; 2],
    /// The posture a finger of more joints than its tip needs is held toward: where it
    /// started.
    pub rest: [SVector<f64, N>; 2],
    /// The 200 Hz kinematics in use.
    pub kin: Kinematics<N>,
    /// The safe hold's command, while holding.
    pub hold: Option<Command>,
    /// After a hold: the held command and the ticks since the hold ended.
    pub release: Option<(Command, u32)>,
    pub sensed: [Vector2<f64>; 2],
    pub cables: [CableState; 2],
    pub rng: ChaCha8Rng,
    pub tick: u64,
}

impl<const N: usize> ServoData<N> {
    /// The robot at rest with its fingertips at `cmd` (by inverse kinematics), the
    /// object at `object_centre`.
    pub fn new(setup: &Setup<N>, cmd: &Command, object_centre: Point2<f64>, seed: u64) -> Result<Self, String> {
        if !setup.robot.is_consistent() {
            return Err(format!("the robot `{}` has not two fingers of {N} joints", setup.robot.model.name));
        }
        let mut truth = RobotState { q: [SVector::zeros(); 2], qd: [SVector::zeros(); 2] };
        for i in 0..2 {
            let f = setup.robot.finger(i);
            let prev = f.mid_range();
            let mut q = [0.0; N];
            f.ik(cmd[i], &prev, &mut q).map_err(|e| format!("the {} fingertip's start: {e}", f.name))?;
            truth.q[i] = SVector::from(q);
        }
        let x = [tip(&setup.robot, 0, &truth.q[0]), tip(&setup.robot, 1, &truth.q[1])];
        let kin = kinematics(&setup.robot, &setup.gains, &truth.q);
        Ok(ServoData {
            truth,
            object: ObjectState::new(object_centre),
            contact: [Vector2::zeros(); 2],
            q: truth.q,
            x,
            xd: [Vector2::zeros(); 2],
            qd: [SVector::zeros(); 2],
            rest: truth.q,
            kin,
            hold: None,
            release: None,
            sensed: [Vector2::zeros(); 2],
            cables: [CableState::default(); 2],
            rng: ChaCha8Rng::seed_from_u64(seed),
            tick: 0,
        })
    }

    /// Enter the safe hold: the fingertips stay where they are, nothing is rendered.
    pub fn start_hold(&mut self) {
        if self.hold.is_none() {
            self.hold = Some(self.x);
        }
    }

    /// End the hold: the command returns to the person's over [`RELEASE_TICKS`].
    pub fn end_hold(&mut self) {
        if let Some(h) = self.hold.take() {
            self.release = Some((h, 0));
        }
    }

    /// The command in force: held, returning from a hold, or the person's.
    fn command(&mut self, cmd: &Command) -> Command {
        if let Some(h) = self.hold {
            return h;
        }
        match self.release {
            Some((from, k)) if k < RELEASE_TICKS => {
                self.release = Some((from, k + 1));
                let s = f64::from(k + 1) / f64::from(RELEASE_TICKS);
                [from[0] + (cmd[0] - from[0]) * s, from[1] + (cmd[1] - from[1]) * s]
            }
            _ => {
                self.release = None;
                *cmd
            }
        }
    }
}

/// Stage: (true joints) ⇒ (encoder joints, fingertips, filtered tip and joint
/// velocities).
pub fn measure<const N: usize>(setup: &Setup<N>, d: &mut ServoData<N>) {
    let a = (-2.0 * std::f64::consts::PI * setup.velocity_hz * setup.dt).exp();
    for i in 0..2 {
        let tq = d.truth.q[i];
        let q = tq.map(|v| read_encoder(setup.robot.encoder_step, v));
        let x = tip(&setup.robot, i, &q);
        let raw = (x - d.x[i]) / setup.dt;
        d.xd[i] = d.xd[i] * a + raw * (1.0 - a);
        if N > 2 {
            d.qd[i] = d.qd[i] * a + (q - d.q[i]) * ((1.0 - a) / setup.dt);
        }
        d.q[i] = q;
        d.x[i] = x;
    }
}

/// The 200 Hz kinematics from the encoder joints.
pub fn refresh_kinematics<const N: usize>(setup: &Setup<N>, d: &mut ServoData<N>) {
    d.kin = kinematics(&setup.robot, &setup.gains, &d.q);
}

/// Stage: (torques, object) ⇒ (true joints, object, contact forces), over one tick in
/// substeps.
pub fn simulate<const N: usize>(setup: &Setup<N>, d: &mut ServoData<N>, tau: &[SVector<f64, N>; 2]) {
    let h = setup.dt / setup.substeps as f64;
    let r = setup.tip_radius();
    for _ in 0..setup.substeps {
        let tips = [tip(&setup.robot, 0, &d.truth.q[0]), tip(&setup.robot, 1, &d.truth.q[1])];
        let v = [
            jacobian(&setup.robot, 0, &d.truth.q[0]) * d.truth.qd[0],
            jacobian(&setup.robot, 1, &d.truth.q[1]) * d.truth.qd[1],
        ];
        let f = match &setup.object {
            Some(spec) => contact_step(spec, &setup.contact, &mut d.object, &tips, &v, r, h),
            None => [Vector2::zeros(); 2],
        };
        for i in 0..2 {
            step_finger(&setup.robot, &mut d.truth, i, &tau[i], &f[i], h);
        }
        d.contact = f;
    }
}

/// One servo tick at time `t` toward the command `cmd`; `glove_t` is the time of the
/// glove record it came from. Allocates nothing.
pub fn servo_tick<const N: usize>(
    setup: &Setup<N>,
    d: &mut ServoData<N>,
    cmd: &Command,
    t: f64,
    glove_t: f64,
) -> LogRow {
    measure(setup, d);
    let cmd = d.command(cmd);
    let mut tau = [SVector::zeros(); 2];
    for i in 0..2 {
        let posture = Posture { rest: &d.rest[i], q: &d.q[i], qd: &d.qd[i] };
        tau[i] = torque(&setup.robot, &setup.gains, &d.kin[i], &cmd[i], &d.x[i], &d.xd[i], posture);
    }
    simulate(setup, d, &tau);
    let mut render = [0.0; 2];
    let mut delivered = [0.0; 2];
    for i in 0..2 {
        d.sensed[i] = read_force(&setup.sensor, &d.contact[i], &mut d.rng);
        render[i] = if setup.feedback && d.hold.is_none() { setup.cable.render(&d.sensed[i]) } else { 0.0 };
        delivered[i] = setup.cable.step(&mut d.cables[i], render[i]);
    }
    d.tick += 1;
    // The thumb's cable renders the left fingertip, the middle finger's the right.
    LogRow {
        t,
        glove_t,
        cmd,
        pos: d.x,
        force: d.sensed,
        render,
        delivered,
        hold: d.hold.is_some(),
        object_angle: d.object.angle,
        object_force: -(d.contact[0] + d.contact[1]),
        object_centre: d.object.centre,
        touching: d.object.touching,
        joints: d.q.map(|q| {
            let mut j = [0.0; crate::log::MAX_LOGGED_JOINTS];
            for (k, v) in q.iter().take(j.len()).enumerate() {
                j[k] = *v;
            }
            j
        }),
    }
}
