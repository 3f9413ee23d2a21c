//! One file per command body; [`vehicle`] holds what the commands that talk
//! to a vehicle share (link settings, the runtime, the flavour).

pub mod check;
pub mod clear;
pub mod download;
pub mod evaluate;
pub mod export;
pub mod figures;
pub mod fly;
pub mod fly_track;
pub mod plan;
pub mod serve;
pub mod upload;
pub mod vehicle;
