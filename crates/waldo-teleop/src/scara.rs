//! The industrial arm that carries Dexter (Sec. 5.2.2.2): an Adept 1, a four-axis SCARA,
//! here its three translations (the hand keeps its orientation in block stacking).
//!
//! The person's arm is measured by the 6-DOF linkage (Sec. 5.2.1.3) to 0.5 mm; the
//! arm's controller takes each new position as its goal and "generates a smooth and
//! stable trajectory" to it under its speed and acceleration limits (Sec. 5.2.3), so the
//! arm lags the person by the time those limits need, not by the communication. The
//! thesis gives no limits: waldo's are 250 mm/s and 1000 mm/s² ("limited for the safety
//! of the robot hand"), under which a 300 mm reach that a person makes in about 1.2 s
//! takes the arm 1.45 s and ends some 0.3–0.5 s after the person's.
//!
//! The trajectory is the time-optimal one of a point mass with those bounds, re-planned
//! every tick toward the newest goal: the speed wanted along the line to the goal is the
//! largest from which the arm can still stop there, min(v_max, √(2 a_max d)), and the
//! velocity turns toward it by at most a_max·dt per tick. The arm's position is reported
//! to its resolution, 0.04 mm; its workspace (1100 × 350 × 175 mm) bounds every goal.

use nalgebra::Vector3;

/// The arm's limits and resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaraModel {
    /// Speed limit (mm/s) and acceleration limit (mm/s²).
    pub speed_mm_s: f64,
    pub accel_mm_s2: f64,
    /// Positional resolution (mm): the Adept's 0.04 mm.
    pub resolution_mm: f64,
    /// The linkage's resolution of the person's hand (mm, Sec. 5.2.1.3).
    pub linkage_mm: f64,
    /// The workspace, a box: its least and greatest corner (mm, the table's frame).
    pub min_mm: Vector3<f64>,
    pub max_mm: Vector3<f64>,
}

impl ScaraModel {
    /// The Adept 1 with waldo's limits, its workspace from `min_mm`.
    pub fn adept(min_mm: Vector3<f64>) -> Self {
        ScaraModel {
            speed_mm_s: 250.0,
            accel_mm_s2: 1000.0,
            resolution_mm: 0.04,
            linkage_mm: 0.5,
            min_mm,
            max_mm: min_mm + Vector3::new(1100.0, 350.0, 175.0),
        }
    }

    /// A goal within the workspace.
    pub fn clamp(&self, p: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            p.x.clamp(self.min_mm.x, self.max_mm.x),
            p.y.clamp(self.min_mm.y, self.max_mm.y),
            p.z.clamp(self.min_mm.z, self.max_mm.z),
        )
    }

    /// The shortest time (s) the arm takes from rest to rest over `d` mm: the
    /// trapezoidal (or, when short, triangular) speed profile.
    pub fn move_time(&self, d: f64) -> f64 {
        let (v, a) = (self.speed_mm_s, self.accel_mm_s2);
        if d >= v * v / a {
            d / v + v / a
        } else {
            2.0 * (d / a).sqrt()
        }
    }
}

/// The arm's state: where it is, how fast it goes, and the goal it is sent to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaraState {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    /// The acceleration of the last tick (mm/s²).
    pub accel: Vector3<f64>,
    pub goal: Vector3<f64>,
}

impl ScaraState {
    /// At rest at `p`.
    pub fn at(p: Vector3<f64>) -> Self {
        ScaraState { position: p, velocity: Vector3::zeros(), accel: Vector3::zeros(), goal: p }
    }

    /// The position as the arm reports it (its resolution).
    pub fn reported(&self, m: &ScaraModel) -> Vector3<f64> {
        self.position.map(|v| (v / m.resolution_mm).round() * m.resolution_mm)
    }
}

/// The linkage's reading of the person's hand (to its resolution), sent as the arm's
/// new goal within the workspace.
pub fn command(m: &ScaraModel, s: &mut ScaraState, hand_mm: &Vector3<f64>) {
    let read = hand_mm.map(|v| (v / m.linkage_mm).round() * m.linkage_mm);
    s.goal = m.clamp(&read);
}

/// One step of the controller's trajectory over `dt` s: (state, goal) ⇒ state.
pub fn step(m: &ScaraModel, s: &mut ScaraState, dt: f64) {
    let (vmax, amax) = (m.speed_mm_s, m.accel_mm_s2);
    let to = s.goal - s.position;
    let d = to.norm();
    // The speed from which the arm still stops at the goal within its deceleration,
    // for the discrete step: v with v·dt/2 + v²/(2a) = d. Never more than reaches the
    // goal this tick.
    let wanted = if d > 1e-9 {
        let stop = amax * (-dt / 2.0 + ((dt / 2.0).powi(2) + 2.0 * d / amax).sqrt());
        to / d * stop.min(vmax).min(d / dt)
    } else {
        Vector3::zeros()
    };
    let mut dv = wanted - s.velocity;
    let lim = amax * dt;
    if dv.norm() > lim {
        dv *= lim / dv.norm();
    }
    s.accel = dv / dt;
    s.velocity += dv;
    s.position += s.velocity * dt;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> ScaraModel {
        ScaraModel::adept(Vector3::new(0.0, 0.0, 150.0))
    }

    /// A reach from rest: speed and acceleration within the limits at every tick
    /// (finite differences of the positions), the goal reached, in the time-optimal
    /// trapezoid's time to within a few ticks.
    #[test]
    fn a_reach_respects_the_limits_and_takes_the_trapezoids_time() {
        let m = arm();
        let dt = 1e-3;
        for (from, to) in [
            (Vector3::new(100.0, 100.0, 300.0), Vector3::new(500.0, 250.0, 200.0)),
            (Vector3::new(100.0, 100.0, 300.0), Vector3::new(110.0, 100.0, 300.0)),
        ] {
            let mut s = ScaraState::at(from);
            command(&m, &mut s, &to);
            let mut prev = (s.position, s.velocity);
            let mut arrived = None;
            for k in 0..5000 {
                step(&m, &mut s, dt);
                let v = (s.position - prev.0) / dt;
                let a = (v - prev.1) / dt;
                assert!(v.norm() <= m.speed_mm_s + 1e-6, "speed {} at tick {k}", v.norm());
                assert!(a.norm() <= m.accel_mm_s2 * (1.0 + 1e-6), "accel {} at tick {k}", a.norm());
                prev = (s.position, v);
                if arrived.is_none() && (s.position - to).norm() < 0.01 && v.norm() < 1e-6 {
                    arrived = Some((k + 1) as f64 * dt);
                }
            }
            assert!((s.position - to).norm() < 1e-9, "{:?}", s.position);
            let t = arrived.expect("the arm arrives");
            let want = m.move_time((to - from).norm());
            assert!((t - want).abs() < 0.01 + 0.02 * want, "arrived at {t} s, trapezoid {want} s");
        }
    }

    /// The arm follows a person's minimum-jerk reach of 300 mm in 1.2 s behind it: its
    /// peak speed is held at the limit, and it arrives a noticeable time after the hand.
    #[test]
    fn the_arm_lags_a_persons_reach() {
        let m = arm();
        let dt = 1e-3;
        let (a, b) = (Vector3::new(100.0, 175.0, 300.0), Vector3::new(400.0, 175.0, 300.0));
        let mut s = ScaraState::at(a);
        let mut done = None;
        let mut vpeak: f64 = 0.0;
        for k in 0..4000 {
            let t = k as f64 * dt;
            let tau = (t / 1.2).min(1.0);
            let hand = a + (b - a) * (10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5));
            command(&m, &mut s, &hand);
            step(&m, &mut s, dt);
            vpeak = vpeak.max(s.velocity.norm());
            if done.is_none() && (s.position - b).norm() < 0.5 {
                done = Some(t);
            }
        }
        let lag = done.unwrap() - 1.2;
        assert!((0.2..0.8).contains(&lag), "lag {lag} s");
        assert!((vpeak - m.speed_mm_s).abs() < 1e-6);
    }

    #[test]
    fn goals_are_read_to_the_linkage_and_kept_in_the_workspace() {
        let m = arm();
        let mut s = ScaraState::at(Vector3::new(10.0, 10.0, 200.0));
        command(&m, &mut s, &Vector3::new(1200.26, -5.0, 100.0));
        assert_eq!(s.goal, Vector3::new(1100.0, 0.0, 150.0));
        command(&m, &mut s, &Vector3::new(200.26, 20.74, 180.1));
        assert!((s.goal - Vector3::new(200.5, 20.5, 180.0)).norm() < 1e-12);
        s.position = Vector3::new(1.013, 2.0, 3.0);
        assert!((s.reported(&m).x - 1.0).abs() < 1e-12);
    }
}
