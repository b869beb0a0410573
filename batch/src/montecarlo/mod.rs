//! Monte Carlo evaluation: many seeded simulated runs in parallel, the mean and spread of
//! their metrics, the NEES consistency test over the runs, the ablation comparison, and the
//! sweep over the simulated sensors' noise scale.
//! docs/montecarlo.md gives the formulas and measured figures.
//!
//! ```no_run
//! use rio_batch::montecarlo::{aggregate, run_all, MonteCarloConfig};
//! let config = MonteCarloConfig { runs: 5, ..MonteCarloConfig::default() };
//! let runs = run_all(&config, None, &|| {});
//! let report = aggregate(&config, runs);
//! println!("{}", report.format_table());
//! ```

pub mod aggregate;
pub mod calibration_offset;
pub mod consistency;
pub mod runner;
pub mod stats;
pub mod sweep;

pub use aggregate::{aggregate, Comparison, MetricSummaries, MonteCarloReport, VariantReport};
pub use calibration_offset::{BadCalibrationOffset, CalibrationOffset};
pub use consistency::{average_nees_bounds, consistency, Consistency};
pub use runner::{run_all, run_seed, MonteCarloConfig, RunFailure, RunRecord};
pub use stats::Summary;
pub use sweep::{MeanStd, SweepRow};
