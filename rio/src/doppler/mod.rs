pub mod direction_prior;
pub mod field_of_view;
pub mod noise_level;
pub mod ransac;
pub mod static_points;
pub mod unwrap;
