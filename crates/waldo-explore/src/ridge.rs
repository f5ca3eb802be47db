//! Ridges found from the fingertip's path (Sec. 3.3.4): rolling counter-clockwise over a
//! convex outline, the surface normal under the tip only ever turns counter-clockwise; a
//! bump on the surface tilts it back on the bump's near flank. A pass whose normal,
//! smoothed by its running median over [`SMOOTH_MM`] either side, turns back by more than
//! [`TURN_BACK_RAD`] (or, on a noisy pass, [`NOISE_FACTOR`] times the noise of that
//! median, measured from the pass itself) within [`WINDOW_MM`] has met a ridge, placed at
//! the touch that stands out farthest from the chord across the disturbance.

use nalgebra::{Point2, Vector2};

use crate::estimate::Touch;

/// Turning back of the smoothed normal that marks a ridge (rad).
pub const TURN_BACK_RAD: f64 = 0.3;
/// The normal is smoothed by its running median over this much path either side (mm).
pub const SMOOTH_MM: f64 = 2.0;
/// Times the smoothed normal's noise (the raw normal's standard deviation, estimated from
/// the pass, times 1.25 over the square root of the touches a median takes) that the
/// turning back must also exceed.
pub const NOISE_FACTOR: f64 = 6.0;
/// Arc within which the turning back is looked for (mm).
pub const WINDOW_MM: f64 = 8.0;
/// Ridges closer than this are one (mm).
pub const MERGE_MM: f64 = 5.0;

/// Ridge crests found in the touches, pass by pass (object frame).
pub fn find_ridges(touches: &[Touch]) -> Vec<Point2<f64>> {
    let mut found: Vec<Point2<f64>> = Vec::new();
    let mut start = 0;
    while start < touches.len() {
        let pass = touches[start].pass;
        let end = touches[start..].iter().position(|t| t.pass != pass).map_or(touches.len(), |k| start + k);
        for p in ridges_in_pass(&touches[start..end]) {
            if found.iter().all(|q| (q - p).norm() > MERGE_MM) {
                found.push(p);
            }
        }
        start = end;
    }
    found
}

fn ridges_in_pass(t: &[Touch]) -> Vec<Point2<f64>> {
    let n = t.len();
    let mut arc = Vec::with_capacity(n);
    let mut s = 0.0;
    for k in 0..n {
        if k > 0 {
            s += (t[k].centre - t[k - 1].centre).norm();
        }
        arc.push(s);
    }
    // The normal's running median over SMOOTH_MM of path either side: robust to the spikes
    // of a noisy pass, and short beside a ridge's flank.
    let mut angles = Vec::with_capacity(n);
    let mut in_window = 0usize;
    let (mut lo, mut hi) = (0, 0);
    let mut buf: Vec<f64> = Vec::new();
    for k in 0..n {
        while arc[k] - arc[lo] > SMOOTH_MM {
            lo += 1;
        }
        hi = hi.max(k);
        while hi + 1 < n && arc[hi + 1] - arc[k] <= SMOOTH_MM {
            hi += 1;
        }
        buf.clear();
        buf.extend(t[lo..=hi].iter().map(|x| x.normal_angle));
        buf.sort_by(f64::total_cmp);
        angles.push(buf[buf.len() / 2]);
        in_window += buf.len();
    }
    // The threshold follows the pass's own noise: the spread of the raw normal's turning
    // from one touch to the next (its median absolute deviation, robust to the ridge
    // itself), over the square root of the touches a median takes (at its efficiency,
    // 1/1.25), scaled to the largest excursion a window of such noise would show.
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1].normal_angle - w[0].normal_angle).collect();
    let threshold = if steps.len() < 8 {
        TURN_BACK_RAD
    } else {
        steps.sort_by(f64::total_cmp);
        let med = steps[steps.len() / 2];
        let mut dev: Vec<f64> = steps.iter().map(|d| (d - med).abs()).collect();
        dev.sort_by(f64::total_cmp);
        let sigma = 1.4826 * dev[dev.len() / 2] / std::f64::consts::SQRT_2;
        let per = (in_window as f64 / n as f64).max(1.0);
        TURN_BACK_RAD.max(NOISE_FACTOR * 1.25 * sigma / per.sqrt())
    };
    // Touches where the normal has turned back from its largest value in the window.
    let mut flagged = Vec::new();
    let mut lo = 0;
    for k in 0..n {
        while arc[k] - arc[lo] > WINDOW_MM {
            lo += 1;
        }
        let peak = angles[lo..=k].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if peak - angles[k] > threshold {
            flagged.push(k);
        }
    }
    let mut out = Vec::new();
    let mut g = 0;
    while g < flagged.len() {
        let mut h = g;
        while h + 1 < flagged.len() && arc[flagged[h + 1]] - arc[flagged[h]] < 2.0 * WINDOW_MM {
            h += 1;
        }
        let (s0, s1) = (arc[flagged[g]] - WINDOW_MM, arc[flagged[h]] + WINDOW_MM);
        let a = (0..n).find(|&k| arc[k] >= s0).unwrap_or(0);
        let b = (0..n).rev().find(|&k| arc[k] <= s1).unwrap_or(n - 1);
        if b > a + 2 {
            let d = (t[b].point - t[a].point).try_normalize(1e-9).unwrap_or(Vector2::x());
            let out_dir = Vector2::new(d.y, -d.x);
            let best = (a..=b).max_by(|&i, &j| {
                let hi = (t[i].point - t[a].point).dot(&out_dir);
                let hj = (t[j].point - t[a].point).dot(&out_dir);
                hi.total_cmp(&hj)
            });
            if let Some(k) = best {
                out.push(t[k].point);
            }
        }
        g = h + 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Touches every 0.25 mm along a circle of radius 20, counter-clockwise, their normals
    /// disturbed by Gaussian noise of `sigma` (rad) and, with `ridge`, a 1.5 mm bump 4 mm
    /// wide whose crest is at 20 mm of arc.
    fn pass(sigma: f64, ridge: bool, seed: u64) -> Vec<Touch> {
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut uniform = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let mut gauss = move || (-2.0 * uniform().ln()).sqrt() * (2.0 * std::f64::consts::PI * uniform()).cos();
        (0..240)
            .map(|k| {
                let s = k as f64 * 0.25;
                let a = s / 20.0;
                let d = s - 20.0;
                // The bump's own normal: tilted back by the angle of its slope.
                let (bump, tilt) = if ridge && d.abs() < 2.0 {
                    (
                        0.75 * (1.0 + (std::f64::consts::PI * d / 2.0).cos()),
                        (0.75 * std::f64::consts::FRAC_PI_2 * (std::f64::consts::PI * d / 2.0).sin()).atan(),
                    )
                } else {
                    (0.0, 0.0)
                };
                let u = Vector2::new(a.cos(), a.sin());
                Touch {
                    point: Point2::from(u * (20.0 + bump)),
                    normal_angle: a + tilt + sigma * gauss(),
                    pass: 0,
                    centre: Point2::from(u * 28.0),
                }
            })
            .collect()
    }

    #[test]
    fn a_smooth_pass_has_no_ridge_even_with_noisy_normals() {
        assert!(find_ridges(&pass(0.0, false, 1)).is_empty());
        // Noise of 0.05 rad per touch turns the normal back by more than the noiseless
        // threshold somewhere in almost any pass; the threshold follows the noise instead.
        for seed in 1..=20 {
            let t = pass(0.05, false, seed);
            assert!(find_ridges(&t).is_empty(), "seed {seed}: {:?}", find_ridges(&t));
        }
    }

    #[test]
    fn a_ridge_is_found_at_its_crest_with_and_without_noise() {
        let crest = Point2::new(21.5 * 1.0f64.cos(), 21.5 * 1.0f64.sin());
        for (sigma, seed) in [(0.0, 1), (0.05, 1), (0.05, 2), (0.05, 3)] {
            let found = find_ridges(&pass(sigma, true, seed));
            assert_eq!(found.len(), 1, "σ {sigma} seed {seed}: {found:?}");
            assert!((found[0] - crest).norm() < 2.0, "σ {sigma} seed {seed}: {found:?}");
        }
    }
}
