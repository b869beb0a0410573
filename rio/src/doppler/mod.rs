pub mod ransac;
pub mod screen;
pub mod unwrap;
