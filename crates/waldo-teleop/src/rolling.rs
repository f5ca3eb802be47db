//! The simulated operator's thumb–index rolling postures (knob turning, Sec. 5.2.4.2).
//!
//! To roll a cylinder between two fingers a person holds it between the thumb and the
//! index pads and slides the pads past each other along the finger: the index reaches
//! out while the thumb draws back, and the other way. [`RollPath`] tabulates the person's true postures over the two
//! things the person controls: the separation w of the thumb and index tips, along the
//! person's own pinch from touching to open (joints interpolated, as the squeeze of
//! [`crate::operator`]), and the shear b: from the natural posture at w, with tips T and
//! I, each tip moved b along the index's distal phalanx u there, the way the pads slide
//! along the finger:
//!
//!   thumb = T − b u,   index = I + b u;
//!
//! where the thumb can go no further (a thumb near the end of its reach) the index
//! rolls on for both, so that the pads still slide 2b past each other.
//!
//! The postures come from the true hand's inverse kinematics (`waldo-hand`: `thumb_ik`,
//! `finger_ik`), once per grid point; between grid points the joints are interpolated.
//! A hand rolls only so far: each separation keeps the widest shear each way, in 1 mm
//! steps up to [`SHEAR_MM`], that both tips reach at it.

use nalgebra::{Unit, Vector3};
use waldo_glove::Wearer;
use waldo_hand::{finger_ik, forward_kinematics, thumb_ik, Finger, HandData, HandJoints, HandModel, ThumbIkOptions};

use crate::operator::{canonical, lerp, pinch_ends};

/// The shear each way a person rolls (mm), at most.
pub const SHEAR_MM: f64 = 10.0;
/// Points along the pinch path.
const PATH_N: usize = 81;
const B_STEP_MM: f64 = 1.0;
/// How far the index's abduction may move from the pinch's as it rolls (rad, 10°).
const MAX_ABD_CHANGE_RAD: f64 = 0.175;

/// The tabulated postures.
#[derive(Debug, Clone)]
pub struct RollPath {
    /// The true separation at each point of the pinch path (increasing).
    w: Vec<f64>,
    /// The shear grid (mm), −SHEAR_MM..SHEAR_MM.
    b: Vec<f64>,
    /// The widest shear at each point (mm), toward −b and toward +b.
    reach: Vec<[f64; 2]>,
    /// Postures, path-major: `postures[i * b.len() + j]` at (w[i], b[j]); beyond a
    /// point's reach the nearest reachable one.
    postures: Vec<HandJoints>,
}

impl RollPath {
    /// The rolling postures of `wearer`'s true hand.
    pub fn new(wearer: &Wearer) -> Result<Self, String> {
        let model = HandModel::new(wearer.profile);
        let mut data = HandData::new();
        let (closed, open) = pinch_ends(wearer, &model, Finger::Index)?;
        let nb = (2.0 * SHEAR_MM / B_STEP_MM).round() as usize + 1;
        let b: Vec<f64> = (0..nb).map(|j| -SHEAR_MM + 2.0 * SHEAR_MM * j as f64 / (nb - 1) as f64).collect();
        let centre = nb / 2;
        // A fingertip placed to a tenth of a millimetre: far below what a person controls.
        let iko = ThumbIkOptions { tolerance_mm: 0.1, max_iterations: 200 };
        let (mut w, mut reach, mut postures) = (Vec::new(), Vec::new(), Vec::with_capacity(PATH_N * nb));
        for k in 0..PATH_N {
            let natural = canonical(&model, &lerp(&closed, &open, k as f64 / (PATH_N - 1) as f64))
                .ok_or("a pinch posture has no glove reading")?;
            forward_kinematics(&model, &mut data, &natural);
            let (t, i) = (data.tip(Finger::Thumb), data.tip(Finger::Index));
            let across = i - t;
            let sep = across.norm();
            // u: along the index's distal phalanx (its tip frame's x axis): the pads slide
            // along the finger, which stays in its plane.
            let u = Unit::new_normalize(data.tip_frame(Finger::Index).rotation * Vector3::x());
            let row = postures.len();
            postures.resize(row + nb, natural);
            // Outward from b = 0 each way, until either tip cannot follow.
            let mut r = [0.0; 2];
            for (side, sign) in [(0usize, -1isize), (1, 1)] {
                // The thumb's own share of the shear so far, and its posture there.
                let (mut thumb_b, mut thumb_j) = (0.0, natural.thumb);
                for step in 1..=centre {
                    let j = (centre as isize + sign * step as isize) as usize;
                    let bj = b[j];
                    // Where the thumb can go no further, the index rolls for both.
                    if let Ok(th) = thumb_ik(&model, &(t - u.into_inner() * bj), &natural.thumb, &iko, &mut data) {
                        (thumb_b, thumb_j) = (bj, th.joints);
                    }
                    let index_b = 2.0 * bj - thumb_b;
                    let Ok(ix) =
                        finger_ik(&model, Finger::Index, &(i + u.into_inner() * index_b), natural.fingers[0].abd)
                    else {
                        break;
                    };
                    // A finger rolls by flexing, not by swinging sideways: its abduction
                    // stays within a few degrees of the pinch's and its flexion within a
                    // hand's range.
                    let q = ix.joints;
                    if (q.abd - natural.fingers[0].abd).abs() > MAX_ABD_CHANGE_RAD
                        || !(-0.35..=1.75).contains(&q.mpj)
                        || !(0.0..=1.9).contains(&q.pij)
                    {
                        break;
                    }
                    let mut jn = natural;
                    jn.thumb = thumb_j;
                    jn.fingers[0] = ix.joints;
                    postures[row + j] = jn;
                    r[side] = bj.abs();
                }
                // Beyond the reach, the posture at the reach.
                let last = (r[side] / B_STEP_MM).round() as isize;
                let edge = postures[(row as isize + centre as isize + sign * last) as usize];
                for step in last + 1..=centre as isize {
                    postures[(row as isize + centre as isize + sign * step) as usize] = edge;
                }
            }
            w.push(sep.max(w.last().map_or(0.0, |v: &f64| v + 1e-6)));
            reach.push(r);
        }
        Ok(RollPath { w, b, reach, postures })
    }

    /// The narrowest (touching) and widest separations (mm).
    pub fn narrowest(&self) -> f64 {
        self.w[0]
    }
    pub fn widest(&self) -> f64 {
        self.w[self.w.len() - 1]
    }

    /// The widest shear the hand reaches at separation `w` (mm): toward −b and toward
    /// +b (a thumb near the end of its range may roll one way only).
    pub fn shear_at(&self, w: f64) -> [f64; 2] {
        let (i, _) = cell(&self.w, w);
        [self.reach[i][0].min(self.reach[i + 1][0]), self.reach[i][1].min(self.reach[i + 1][1])]
    }

    /// The posture at separation `w` and shear `b` (mm), both clamped to what the hand
    /// reaches.
    pub fn posture(&self, w: f64, b: f64) -> HandJoints {
        let (i, s) = cell(&self.w, w);
        let [lo, hi] = self.shear_at(w);
        let (j, t) = cell(&self.b, b.clamp(-lo, hi));
        let nb = self.b.len();
        let at = |i: usize, j: usize| &self.postures[i * nb + j];
        let lo = lerp(at(i, j), at(i, j + 1), t);
        let hi = lerp(at(i + 1, j), at(i + 1, j + 1), t);
        lerp(&lo, &hi, s)
    }
}

/// The grid cell of `x` in the increasing `grid` and the fraction across it, clamped.
fn cell(grid: &[f64], x: f64) -> (usize, f64) {
    let n = grid.len();
    let x = x.clamp(grid[0], grid[n - 1]);
    let k = grid.partition_point(|g| *g <= x).clamp(1, n - 1) - 1;
    (k, ((x - grid[k]) / (grid[k + 1] - grid[k])).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use waldo_glove::{Imperfections, ProfileDraw};

    fn wearer(seed: u64) -> Wearer {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut w = Wearer::draw(&ProfileDraw::default(), &mut rng);
        w.imperfections = Imperfections { deformation: false, ..Imperfections::ideal() };
        w
    }

    /// The tips are where the rolling law puts them: at shear 0 the separation is w; the
    /// shear moves the two tips 2b against each other across the pinch line and keeps
    /// their midpoint; every hand rolls a few millimetres each way where it holds a knob.
    #[test]
    fn postures_put_the_tips_where_the_rolling_law_says() {
        for seed in [1, 2, 3, 4, 1004, 1008] {
            let path = RollPath::new(&wearer(seed)).expect("the hand rolls");
            let model = HandModel::new(wearer(seed).profile);
            let mut data = HandData::new();
            let mut tips = |j: &HandJoints| {
                forward_kinematics(&model, &mut data, j);
                (data.tip(Finger::Thumb), data.tip(Finger::Index))
            };
            for w in [50.0, 57.5, 65.0] {
                let (t0, i0) = tips(&path.posture(w, 0.0));
                assert!(((i0 - t0).norm() - w).abs() < 0.3, "seed {seed}: {} for {w}", (i0 - t0).norm());
                let [lo, hi] = path.shear_at(w);
                assert!(lo + hi >= 4.0, "seed {seed}: rolls only {lo} + {hi} mm at {w} mm");
                let (tp, ip) = tips(&path.posture(w, hi));
                let (tm, im) = tips(&path.posture(w, -lo));
                let span = lo + hi;
                assert!((ip - im).normalize().dot(&(tp - tm).normalize()) < -0.99 || (tp - tm).norm() < 0.5 * span);
                // The pads slide 2(lo + hi) past each other (to the joints' interpolation
                // between points of the path).
                let slid = (ip - tp) - (im - tm);
                assert!((slid.norm() - 2.0 * span).abs() < 1.5, "seed {seed}, w {w}: slid {}", slid.norm());
                // Beyond the reach the posture is the reach's.
                assert_eq!(path.posture(w, hi + 5.0), path.posture(w, hi));
                assert_eq!(path.posture(w, -lo - 5.0), path.posture(w, -lo));
            }
            assert!(path.narrowest() < 30.0 && path.widest() > 80.0, "{} {}", path.narrowest(), path.widest());
        }
    }

    #[test]
    fn cells_clamp_and_interpolate() {
        let g = [0.0, 1.0, 3.0];
        assert_eq!(cell(&g, -1.0), (0, 0.0));
        assert_eq!(cell(&g, 0.5), (0, 0.5));
        assert_eq!(cell(&g, 2.0), (1, 0.5));
        assert_eq!(cell(&g, 3.0), (1, 1.0));
        assert_eq!(cell(&g, 9.0), (1, 1.0));
    }
}
