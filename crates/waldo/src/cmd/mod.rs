//! One module per command family.

pub mod demo;
pub mod hand;
