//! Data association between radar scans.

pub mod hungarian;
