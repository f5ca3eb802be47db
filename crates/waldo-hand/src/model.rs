//! The kinematic model of one hand: what does not change from pose to pose.
//!
//! As in Pinocchio, the model is kept apart from the data of an evaluation
//! ([`crate::HandData`]) and the algorithms are free functions taking both
//! ([`crate::kinematics`], [`crate::jacobian`], [`crate::ik`]).

use crate::finger::Finger;
use crate::profile::HandProfile;

/// The immutable kinematic model of one hand, built from a profile.
#[derive(Debug, Clone)]
pub struct HandModel {
    profile: HandProfile,
    /// Per parallel finger: the flexion γ at which the planar reach |l1 + l2 e^{3iγ} +
    /// l3 e^{5iγ}| first stops shrinking (Eq. 4-31); IK's search range.
    pub(crate) gamma_max: [f64; 4],
}

impl HandModel {
    /// Build the model of a (validated) profile.
    pub fn new(profile: HandProfile) -> Self {
        let gamma_max = Finger::PARALLEL.map(|f| {
            let l = profile.finger(f).lengths;
            first_reach_minimum(l[1], l[2], l[3])
        });
        HandModel { profile, gamma_max }
    }

    /// The profile this model was built from.
    pub fn profile(&self) -> &HandProfile {
        &self.profile
    }
}

/// The squared planar reach of the three phalanges with PIJ = 3γ, DIJ = 2γ (Eq. 4-31).
#[inline]
pub(crate) fn reach_sq(l1: f64, l2: f64, l3: f64, g: f64) -> f64 {
    l1 * l1
        + l2 * l2
        + l3 * l3
        + 2.0 * l1 * l2 * (3.0 * g).cos()
        + 2.0 * l1 * l3 * (5.0 * g).cos()
        + 2.0 * l2 * l3 * (2.0 * g).cos()
}

/// d reach_sq / dγ.
#[inline]
pub(crate) fn reach_sq_dg(l1: f64, l2: f64, l3: f64, g: f64) -> f64 {
    -6.0 * l1 * l2 * (3.0 * g).sin() - 10.0 * l1 * l3 * (5.0 * g).sin() - 4.0 * l2 * l3 * (2.0 * g).sin()
}

/// The first γ > 0 at which the reach of Eq. 4-31 stops decreasing (capped at π/3,
/// i.e. PIJ = 180°). On [0, γ_max] the reach is strictly decreasing, so each reachable
/// distance has exactly one γ there: the thesis's "minimum, positive real root".
fn first_reach_minimum(l1: f64, l2: f64, l3: f64) -> f64 {
    let cap = std::f64::consts::FRAC_PI_3;
    let n = 600;
    let mut prev = 1e-9;
    for i in 1..=n {
        let g = cap * i as f64 / n as f64;
        if reach_sq_dg(l1, l2, l3, g) >= 0.0 {
            // Refine the sign change of the derivative by bisection.
            let (mut lo, mut hi) = (prev, g);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if reach_sq_dg(l1, l2, l3, mid) < 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return lo;
        }
        prev = g;
    }
    cap
}
