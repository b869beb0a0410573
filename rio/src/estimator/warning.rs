//! What the estimator and its stages had to skip or repair, as values.
//!
//! The estimator never prints: a [`ScanReport`](super::ScanReport), a
//! [`StageReport`](super::StageReport) and
//! [`RioEstimator::take_warnings`](super::RioEstimator::take_warnings) carry
//! [`EstimatorWarning`]s, and whoever shows them formats them with `Display` (the text
//! given with each variant).

use crate::doppler::unwrap::DopplerUnwrapError;
use eskf::{FilterError, Time};
use serde::{Serialize, Serializer};
use std::fmt;

/// One thing the estimator or a stage skipped or repaired, with the figures it was about.
///
/// A stage of a plug-in author reports its own with [`EstimatorWarning::Stage`] (most
/// easily through [`StageReport::warn`](super::StageReport::warn)).
#[derive(Clone, Debug, PartialEq)]
pub enum EstimatorWarning {
    /// `IMU sample at T is not after LAST: skipped`: an IMU sample not later than the
    /// state's time (out of order or repeated).
    ImuNotAfter {
        /// The sample's time.
        t: Time,
        /// The state's time (the last sample propagated to).
        last: Time,
    },
    /// `IMU sample at T is non-finite: skipped`: a NaN or infinite reading (a driver fault).
    ImuNonFinite {
        /// The sample's time.
        t: Time,
    },
    /// `IMU gap of DT s before T`: an IMU interval longer than 0.05 s (propagated over anyway).
    ImuGap {
        /// The interval, s.
        dt: f64,
        /// The time of the sample after the gap.
        before: Time,
    },
    /// `late scan at AT processed at NOW`: a scan older than the state, processed at the
    /// state's time.
    LateScan {
        /// The scan's measurement time.
        at: Time,
        /// The state's time it was processed at.
        now: Time,
    },
    /// `late sample at AT processed at NOW`: a sensor-stage sample older than the state,
    /// processed at the state's time.
    LateSample {
        /// The sample's time.
        at: Time,
        /// The state's time it was processed at.
        now: Time,
    },
    /// `COUNT non-finite points dropped`: radar points with a NaN or infinite value.
    NonFinitePointsDropped {
        /// Points dropped.
        count: usize,
    },
    /// `covariance diagonal entry INDEX is VALUE`: a negative or non-finite variance after a
    /// scan (the scan then fails with an error).
    CovarianceDiagonal {
        /// The error-state index.
        index: usize,
        /// The variance.
        value: f64,
    },
    /// `Doppler unwrapping skipped: ERROR`: the Dopplers were used as measured.
    DopplerUnwrapSkipped {
        /// Why they could not be unwrapped.
        error: DopplerUnwrapError,
    },
    /// `no Doppler update: ERROR`: the ego-velocity model could not be built from the scan.
    NoDopplerUpdate {
        /// Why.
        error: FilterError,
    },
    /// `Doppler residuals SCALE times the working noise level: not a static scene, no
    /// Doppler update`: RANSAC's consensus was a chance one of clutter.
    NotStaticScene {
        /// The residuals' scale over the working noise level.
        scale: f64,
    },
    /// `N Doppler updates in a row failed the gate: velocity covariance widened by (W
    /// m/s)² and the scan taken|still rejected`.
    VelocityReset {
        /// Doppler updates rejected in a row.
        rejected_in_a_row: usize,
        /// The velocity sigma added, m/s.
        widened_m_s: f64,
        /// Whether the scan passed the gate after the widening.
        taken: bool,
    },
    /// `barometer rejected for S s: offset re-anchored`.
    BarometerReanchored {
        /// How long the barometer had been rejected, s.
        rejected_s: f64,
    },
    /// `barometer pressure P Pa at T s: skipped`: a pressure that gives no height.
    BarometerSkipped {
        /// The pressure, Pa.
        pressure_pa: f64,
        /// The sample's time.
        t: Time,
    },
    /// `MESSAGE`: a stage's own warning, for stages outside this crate (plug-ins).
    Stage {
        /// The stage's name ([`ScanStage::name`](super::ScanStage::name)).
        stage: &'static str,
        /// What it had to skip or repair, in words.
        message: String,
    },
}

impl fmt::Display for EstimatorWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use EstimatorWarning::*;
        match self {
            ImuNotAfter { t, last } => write!(f, "IMU sample at {t} is not after {last}: skipped"),
            ImuNonFinite { t } => write!(f, "IMU sample at {t} is non-finite: skipped"),
            ImuGap { dt, before } => write!(f, "IMU gap of {dt:.3} s before {before}"),
            LateScan { at, now } => write!(f, "late scan at {at} processed at {now}"),
            LateSample { at, now } => write!(f, "late sample at {at} processed at {now}"),
            NonFinitePointsDropped { count } => write!(f, "{count} non-finite points dropped"),
            CovarianceDiagonal { index, value } => write!(f, "covariance diagonal entry {index} is {value}"),
            DopplerUnwrapSkipped { error } => write!(f, "Doppler unwrapping skipped: {error}"),
            NoDopplerUpdate { error } => write!(f, "no Doppler update: {error}"),
            NotStaticScene { scale } => write!(
                f,
                "Doppler residuals {scale:.1} times the working noise level: not a static scene, no Doppler update"
            ),
            VelocityReset { rejected_in_a_row, widened_m_s, taken } => write!(
                f,
                "{rejected_in_a_row} Doppler updates in a row failed the gate: velocity covariance widened by \
                 ({widened_m_s:.2} m/s)² and the scan {}",
                if *taken { "taken" } else { "still rejected" }
            ),
            BarometerReanchored { rejected_s } => {
                write!(f, "barometer rejected for {rejected_s:.1} s: offset re-anchored")
            }
            BarometerSkipped { pressure_pa, t } => write!(f, "barometer pressure {pressure_pa} Pa at {t} s: skipped"),
            Stage { message, .. } => f.write_str(message),
        }
    }
}

/// Serialised as its text (what the reports held before warnings were typed).
impl Serialize for EstimatorWarning {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_text_is_the_reports_text() {
        let reset = EstimatorWarning::VelocityReset { rejected_in_a_row: 5, widened_m_s: 0.123, taken: false };
        assert_eq!(
            reset.to_string(),
            "5 Doppler updates in a row failed the gate: velocity covariance widened by (0.12 m/s)² and the scan \
             still rejected"
        );
        let gap = EstimatorWarning::ImuGap { dt: 0.25, before: Time(1_500_000_000) };
        assert_eq!(gap.to_string(), format!("IMU gap of 0.250 s before {}", Time(1_500_000_000)));
        let unwrap = EstimatorWarning::DopplerUnwrapSkipped { error: DopplerUnwrapError::NonFinitePrediction };
        assert_eq!(unwrap.to_string(), "Doppler unwrapping skipped: predicted radar velocity is not finite");
        let own = EstimatorWarning::Stage { stage: "planar_doppler", message: "2 points left out".into() };
        assert_eq!(own.to_string(), "2 points left out");
    }
}
