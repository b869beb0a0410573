//! Data association between radar scans.

pub mod associate;
pub mod cells;
pub mod merge;
