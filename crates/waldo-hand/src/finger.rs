//! The five digits and their names.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// One digit of the hand. `Index`..`Pinky` are the "parallel" fingers of Sec. 4.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Finger {
    Thumb,
    Index,
    Middle,
    Ring,
    Pinky,
}

impl Finger {
    /// All five digits, thumb first (the order of every per-digit array in waldo).
    pub const ALL: [Finger; 5] = [Finger::Thumb, Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky];
    /// The four parallel fingers, index first.
    pub const PARALLEL: [Finger; 4] = [Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky];

    /// Lower-case name, as in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Finger::Thumb => "thumb",
            Finger::Index => "index",
            Finger::Middle => "middle",
            Finger::Ring => "ring",
            Finger::Pinky => "pinky",
        }
    }

    /// Position in [`Finger::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Position among the parallel fingers (index 0 .. pinky 3); `None` for the thumb.
    pub fn parallel_index(self) -> Option<usize> {
        match self {
            Finger::Thumb => None,
            f => Some(f as usize - 1),
        }
    }
}

impl fmt::Display for Finger {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Finger {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "thumb" => Ok(Finger::Thumb),
            "index" => Ok(Finger::Index),
            "middle" => Ok(Finger::Middle),
            "ring" => Ok(Finger::Ring),
            "pinky" | "little" => Ok(Finger::Pinky),
            other => Err(format!("`{other}` names no finger (expected thumb, index, middle, ring or pinky)")),
        }
    }
}
