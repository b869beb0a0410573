pub mod ransac;
pub mod unwrap;
