//! Metrics computed from the sample stream with constant memory: ISO 2631-1 comfort,
//! road holding, packaging and damper loads.

pub mod comfort;
pub mod eusama;
pub mod road_holding;
pub mod wk_filter;
