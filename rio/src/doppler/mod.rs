pub mod direction_noise;
pub mod ransac;
pub mod unwrap;
