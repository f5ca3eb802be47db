//! One module per command family.

pub mod batch;
pub mod calibrate;
pub mod demo;
pub mod explore;
pub mod export;
pub mod grasp;
pub mod hand;
pub mod keypoints;
pub mod plan;
pub mod record;
pub mod retarget;
pub mod rezero;
pub mod robot;
pub mod simulate;
pub mod teleop;
pub mod track;
pub mod view;
