//! Which parameters a calibration fits (free) and which it holds (fixed).
//!
//! The defaults follow the thesis: the pairs in the recording choose the digits (the
//! thumb always, and each paired finger); the method chooses the kinds (offsets only,
//! Sec. 4.2.1.1; plus gains and the thumb's cross gains, 4.2.1.2; plus bone lengths and
//! the knuckle offsets base_z, 4.2.1.2 and 4.2.2.1). To rule out the trivial solutions
//! of Sec. 4.2.1.4 one gain and one length are held: the thumb's TR gain and the index's
//! L1 (the L1 of the first paired finger when the index has no pair).
//!
//! Abduction is chained from the ring (Sec. 4.2.2.2), so the index tip also depends on
//! the middle's and the ring's abduction offset and gain. Each paired finger frees only
//! its own abduction terms: with the index alone (two-finger calibration) the middle-
//! index sensor is treated as absolute, as the thesis does, and the middle and ring
//! terms keep their starting values (they could not be told apart from the index's).

use serde::Serialize;
use waldo_hand::{Finger, ParamId, ParamKind};

use crate::error::CalibError;

/// How much of the model a calibration fits (the progression of Sec. 4.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Angular offsets θ only (Sec. 4.2.1.1).
    Offsets,
    /// Offsets, sensor gains and the thumb's cross gains (Sec. 4.2.1.2, Eq. 4-11..4-13).
    Gains,
    /// Offsets, gains, cross gains, bone lengths and base_z (Eq. 4-14, Sec. 4.2.2.1).
    #[default]
    Full,
}

impl Method {
    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Offsets => "offsets",
            Method::Gains => "gains",
            Method::Full => "full",
        }
    }

    pub(crate) fn includes(self, kind: ParamKind) -> bool {
        match kind {
            ParamKind::Offset => true,
            ParamKind::Gain | ParamKind::CrossGain => self != Method::Offsets,
            ParamKind::Length | ParamKind::BaseZ => self == Method::Full,
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "offsets" => Ok(Method::Offsets),
            "gains" => Ok(Method::Gains),
            "full" => Ok(Method::Full),
            other => Err(format!("`{other}` is no calibration method (expected offsets, gains or full)")),
        }
    }
}

/// The set of free parameters of a fit, over the whole flat vector p.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Selection {
    free: [bool; ParamId::COUNT],
}

impl Selection {
    /// Nothing free.
    pub fn none() -> Self {
        Selection { free: [false; ParamId::COUNT] }
    }

    /// The thesis's default selection for a recording with these pairs: the thumb's
    /// and each paired finger's own parameters of the method's kinds, less the length
    /// and gain held against trivial solutions ([`Selection::default_fixed`]).
    pub fn for_pairs(pairs: &[Finger], method: Method) -> Self {
        let mut s = Selection::none();
        let mut digits = vec![Finger::Thumb];
        digits.extend(pairs.iter().copied().filter(|f| *f != Finger::Thumb));
        for f in digits {
            for id in ParamId::of(f) {
                if method.includes(id.kind()) && !id.is_definitional() {
                    s.free[id.0] = true;
                }
            }
        }
        for id in Self::default_fixed(pairs) {
            s.free[id.0] = false;
        }
        s
    }

    /// The gain and the length held by default (Sec. 4.2.1.4): the thumb's TR gain, and
    /// the index's L1, or the first paired finger's L1 when the index has no pair (so
    /// that the scale of the hand stays fixed whichever fingers are calibrated).
    pub fn default_fixed(pairs: &[Finger]) -> [ParamId; 2] {
        let finger = if pairs.contains(&Finger::Index) {
            Finger::Index
        } else {
            Finger::PARALLEL.into_iter().find(|f| pairs.contains(f)).unwrap_or(Finger::Index)
        };
        [ParamId::THUMB_GAIN_TR, ParamId::finger_length(finger, 1)]
    }

    /// Hold a parameter at its starting value.
    pub fn fix(&mut self, id: ParamId) {
        self.free[id.0] = false;
    }

    /// Fit a parameter. The index's base_z is 0 by definition and cannot be freed.
    pub fn free(&mut self, id: ParamId) -> Result<(), CalibError> {
        if id.is_definitional() {
            return Err(CalibError::BadParam {
                name: id.field(),
                why: "is 0 by definition (the base frame sits on the index metacarpal) and is never fitted".into(),
            });
        }
        self.free[id.0] = true;
        Ok(())
    }

    /// Whether a parameter is free.
    pub fn is_free(&self, id: ParamId) -> bool {
        self.free[id.0]
    }

    /// The free parameters, in [`ParamId`] order.
    pub fn free_ids(&self) -> Vec<ParamId> {
        ParamId::all().filter(|id| self.free[id.0]).collect()
    }

    /// Number of free parameters.
    pub fn count(&self) -> usize {
        self.free.iter().filter(|f| **f).count()
    }
}

/// Parse a parameter name for `--fix`/`--free` (`thumb.gain.tr`, `index.L1`, ...).
pub fn parse_param(name: &str) -> Result<ParamId, CalibError> {
    ParamId::parse(name).ok_or_else(|| CalibError::BadParam {
        name: name.to_string(),
        why: "names no profile parameter (e.g. thumb.gain.tr, index.L1, ring.base_z, thumb.cross.mctwist_tr)".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_finger_full_selection() {
        let s = Selection::for_pairs(&[Finger::Index], Method::Full);
        // Thumb 17 less the TR gain; index 12 own (no base_z) less L1.
        assert_eq!(s.count(), 16 + 11);
        assert!(!s.is_free(ParamId::THUMB_GAIN_TR));
        assert!(!s.is_free(ParamId::finger_length(Finger::Index, 1)));
        assert!(!s.is_free(ParamId::base_z(Finger::Index)));
        assert!(s.is_free(ParamId::finger(Finger::Index, 3)));
        // The middle's and ring's abduction terms are not the index's own.
        assert!(!s.is_free(ParamId::finger(Finger::Middle, 3)));
        assert!(!s.is_free(ParamId::finger(Finger::Ring, 7)));
    }

    #[test]
    fn four_finger_and_method_progression() {
        let pairs = [Finger::Index, Finger::Middle, Finger::Ring];
        let full = Selection::for_pairs(&pairs, Method::Full);
        assert_eq!(full.count(), 16 + 11 + 13 + 13);
        assert!(full.is_free(ParamId::base_z(Finger::Ring)));
        assert!(full.is_free(ParamId::finger(Finger::Middle, 3)));
        let gains = Selection::for_pairs(&pairs, Method::Gains);
        assert_eq!(gains.count(), (5 + 3 + 4) + 3 * 8);
        let offsets = Selection::for_pairs(&pairs, Method::Offsets);
        assert_eq!(offsets.count(), 5 + 3 * 4);
        assert!(ParamId::all().all(|id| !offsets.is_free(id) || id.kind() == ParamKind::Offset));
        assert!(Selection::for_pairs(&[Finger::Ring], Method::Full)
            .free_ids()
            .iter()
            .all(|id| id.digit() == Finger::Thumb || id.digit() == Finger::Ring));
        assert!(!Selection::for_pairs(&[Finger::Ring], Method::Full).is_free(ParamId::finger_length(Finger::Ring, 1)));
    }

    #[test]
    fn overrides() {
        let mut s = Selection::for_pairs(&[Finger::Index], Method::Full);
        s.free(parse_param("thumb.gain.tr").unwrap()).unwrap();
        s.fix(parse_param("thumb.L1").unwrap());
        assert!(s.is_free(ParamId::THUMB_GAIN_TR));
        assert!(!s.is_free(ParamId::thumb_length(1)));
        assert!(s.free(ParamId::base_z(Finger::Index)).is_err());
        assert!(parse_param("thumb.gain.xx").is_err());
        assert_eq!("Gains".parse::<Method>().unwrap(), Method::Gains);
    }
}
