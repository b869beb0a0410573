//! Data association between radar scans.

pub mod associate;
