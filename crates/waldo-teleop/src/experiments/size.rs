//! Object size discrimination (Sec. 5.1.2.1, Figure 5-2): a 75 mm block against blocks
//! of 77.5 to 87.5 mm (differences of 3, 7, 10, 13 and 17 %), each pairing twice: first
//! in decreasing order of difference (17 % first), then in a random order; which block
//! comes first is random in each test. The operator grasps each block twice (the thesis's
//! subjects could ask for the blocks to be exchanged) and names the larger: the one whose
//! contact the operator felt at the wider perceived separation of their own fingers.

use rand::seq::SliceRandom;
use serde::Serialize;

use super::{chooser, coin, trial, Subject};
use crate::error::TeleopError;
use crate::mapping::MappingKind;
use crate::object::ObjectSpec;
use crate::operator::Behaviour;

/// The reference block and the others (mm).
pub const REFERENCE_MM: f64 = 75.0;
pub const OTHERS_MM: [f64; 5] = [87.5, 85.0, 82.5, 80.0, 77.5];
/// Grasps of each block per test.
pub const GRASPS_PER_BLOCK: usize = 2;

/// Success rate per size difference.
#[derive(Debug, Clone, Serialize)]
pub struct SizeRow {
    pub other_mm: f64,
    pub difference_percent: f64,
    pub trials: usize,
    pub correct: usize,
    pub success_rate: f64,
}

/// Run the protocol on `operators` simulated operators.
pub fn run(operators: usize, seed: u64, feedback: bool) -> Result<Vec<SizeRow>, TeleopError> {
    let mut rng = chooser(seed);
    let mut correct = [0usize; 5];
    let mut trials = [0usize; 5];
    let mut noise = seed.wrapping_mul(7919);
    for k in 0..operators {
        let subject = Subject::new(seed, k)?;
        for i in pairing_order(&mut rng) {
            let big_first = coin(&mut rng);
            let sizes = if big_first { [OTHERS_MM[i], REFERENCE_MM] } else { [REFERENCE_MM, OTHERS_MM[i]] };
            let mut perceived = [0.0; 2];
            for (b, w) in sizes.iter().enumerate() {
                for _ in 0..GRASPS_PER_BLOCK {
                    noise += 1;
                    let t = trial(
                        &subject,
                        noise,
                        ObjectSpec::rigid_block(*w),
                        Behaviour::Size { target_n: 2.0 },
                        feedback,
                        MappingKind::Distance,
                        5.0,
                        false,
                    )?;
                    perceived[b] += t.judgment.contact_mm.unwrap_or(0.0) / GRASPS_PER_BLOCK as f64;
                }
            }
            let says_first_larger = perceived[0] > perceived[1];
            trials[i] += 1;
            if says_first_larger == big_first {
                correct[i] += 1;
            }
        }
    }
    Ok(rows(&correct, &trials))
}

/// The order of the pairings: every size difference from the largest down, then every
/// one again in a shuffled order.
pub fn pairing_order(rng: &mut rand_chacha::ChaCha8Rng) -> Vec<usize> {
    let mut order: Vec<usize> = (0..OTHERS_MM.len()).collect();
    let mut second = order.clone();
    second.shuffle(rng);
    order.extend(second);
    order
}

/// The table of the answers: correct of trials at each size difference.
pub fn rows(correct: &[usize; 5], trials: &[usize; 5]) -> Vec<SizeRow> {
    (0..OTHERS_MM.len())
        .map(|i| SizeRow {
            other_mm: OTHERS_MM[i],
            difference_percent: ((OTHERS_MM[i] / REFERENCE_MM - 1.0) * 100.0).round(),
            trials: trials[i],
            correct: correct[i],
            success_rate: correct[i] as f64 / trials[i].max(1) as f64,
        })
        .collect()
}
