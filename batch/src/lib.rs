//! The estimator in batch: over a recording or a simulated flight ([`run`]), many seeded
//! simulated runs in parallel with their statistics ([`montecarlo`]), and the noise a
//! simulated run's estimator is given ([`EstimatorNoise`]: its defaults, or the
//! simulator's as a consistency reference).

pub mod estimator_noise;
pub mod matched;
pub mod montecarlo;
pub mod rerun;
pub mod run;

pub use estimator_noise::EstimatorNoise;
pub use matched::matched_estimator_config;
