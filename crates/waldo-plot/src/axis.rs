//! Axis ranges and "nice" ticks (steps of 1, 2 or 5 × 10ᵏ), and their labels.

/// A closed data interval `[lo, hi]` that grows to cover values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub lo: f64,
    pub hi: f64,
}

impl Range {
    /// The empty range (covers nothing yet).
    pub const EMPTY: Range = Range { lo: f64::INFINITY, hi: f64::NEG_INFINITY };

    /// Whether no finite value has been added.
    pub fn is_empty(&self) -> bool {
        !(self.lo <= self.hi)
    }

    /// Grow to cover `v`; non-finite values are ignored.
    pub fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    /// The smallest range covering both.
    pub fn union(self, o: Range) -> Range {
        Range { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }
}

/// Ticks chosen for an axis: the axis runs from the first tick to the last, so every
/// covered value lies inside.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Tick values, ascending; the first and last are the axis ends.
    pub values: Vec<f64>,
    /// Distance between ticks.
    pub step: f64,
}

impl Ticks {
    /// Axis start.
    pub fn lo(&self) -> f64 {
        self.values[0]
    }
    /// Axis end.
    pub fn hi(&self) -> f64 {
        *self.values.last().expect("ticks are never empty")
    }
    /// A value's label, with as many decimals as the step needs.
    pub fn label(&self, v: f64) -> String {
        format_tick(v, self.step)
    }
}

/// The nice step nearest to `raw` from above: 1, 2, 2.5 or 5 × 10ᵏ.
fn nice_step(raw: f64) -> f64 {
    let e = raw.log10().floor();
    let base = 10f64.powf(e);
    let m = raw / base;
    let n = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 2.5 {
        2.5
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    n * base
}

/// Ticks for a range, aiming at about `target` intervals. An empty range becomes
/// [0, 1]; a single value v becomes an interval around v.
pub fn ticks(r: Range, target: usize) -> Ticks {
    let (mut lo, mut hi) = if r.is_empty() { (0.0, 1.0) } else { (r.lo, r.hi) };
    if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()).max(1e-300) * 16.0 {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        lo -= pad;
        hi += pad;
    }
    let target = target.max(2) as f64;
    let mut step = nice_step((hi - lo) / target);
    // Too many ticks when the ends round outward: take the next step up.
    loop {
        let a = (lo / step).floor();
        let b = (hi / step).ceil();
        if b - a <= target * 1.6 || !step.is_finite() {
            let n = (b - a).round() as i64;
            let values = (0..=n).map(|i| clean((a + i as f64) * step, step)).collect();
            return Ticks { values, step };
        }
        step = nice_step(step * 1.01);
    }
}

/// Round away the float noise of `k · step` (so 0.30000000000000004 prints as 0.3).
fn clean(v: f64, step: f64) -> f64 {
    let q = step / 1000.0;
    let r = (v / q).round() * q;
    if r.abs() < q {
        0.0
    } else {
        r
    }
}

/// Format a tick value with the decimals its step needs (none for steps ≥ 1).
pub fn format_tick(v: f64, step: f64) -> String {
    let mut decimals = 0usize;
    if step > 0.0 && step.is_finite() {
        while decimals < 12 {
            let m = step * 10f64.powi(decimals as i32);
            if (m - m.round()).abs() <= 1e-9 * m.max(1.0) {
                break;
            }
            decimals += 1;
        }
    }
    let s = format!("{:.*}", decimals.min(12), v);
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// A linear map from data to pixels.
#[derive(Debug, Clone, Copy)]
pub struct Scale {
    pub d0: f64,
    pub d1: f64,
    pub p0: f64,
    pub p1: f64,
}

impl Scale {
    /// Pixel coordinate of a data value.
    pub fn map(&self, v: f64) -> f64 {
        if self.d1 == self.d0 {
            return (self.p0 + self.p1) / 2.0;
        }
        self.p0 + (v - self.d0) / (self.d1 - self.d0) * (self.p1 - self.p0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cover(lo: f64, hi: f64) -> Ticks {
        let mut r = Range::EMPTY;
        r.add(lo);
        r.add(hi);
        ticks(r, 5)
    }

    #[test]
    fn ticks_cover_and_are_nice() {
        for (lo, hi) in [(0.0, 1.0), (-3.2, 17.9), (0.001, 0.0047), (1e6, 3.3e6), (-0.2, -0.1), (5.0, 5.0), (0.0, 0.0)]
        {
            let t = cover(lo, hi);
            assert!(t.lo() <= lo && t.hi() >= hi, "{lo}..{hi}: {:?}", t);
            assert!(t.values.len() >= 2 && t.values.len() <= 10, "{lo}..{hi}: {:?}", t);
            for w in t.values.windows(2) {
                assert!(((w[1] - w[0]) - t.step).abs() < t.step * 1e-6);
            }
        }
    }

    #[test]
    fn labels_have_the_decimals_the_step_needs() {
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(2.5, 2.5), "2.5");
        assert_eq!(format_tick(5.0, 2.5), "5.0");
        assert_eq!(format_tick(0.25, 0.25), "0.25");
        assert_eq!(format_tick(-0.0, 0.5), "0.0");
        assert_eq!(format_tick(150.0, 50.0), "150");
    }

    #[test]
    fn empty_range_is_unit() {
        let t = ticks(Range::EMPTY, 5);
        assert_eq!(t.lo(), 0.0);
        assert_eq!(t.hi(), 1.0);
    }
}
