//! The barometer stage: the height from static pressure, with the barometer's offset as
//! a state (docs/rio.md, "Barometer"). A barometer knows height changes well and its
//! absolute height not at all: the pressure at the ground is unknown and drifts with the
//! weather and the room, so the offset `b` (model.rs) starts at the first sample as
//! `h − p_z`, correlated with the height it is anchored to, and then walks at
//! `offset_drift_m_per_sqrt_s`. The barometer holds the height where the radar has nothing
//! vertical to see, and gives way to it where the radar does.
//!
//! The samples are fused as means over `window_s` (window.rs): the white noise, learnt
//! from the data, averages down, the noise neighbouring samples share does not.
//!
//! Real barometers see gusts, door slams and prop wash: pressure transients of metres
//! for a second or two. The stage is robust to them in two steps. An innovation beyond
//! the χ²₁ gate (`gate_probability`) is rejected and counted; one beyond `huber_k`
//! standard deviations is down-weighted as by a Huber loss (its variance scaled by `|z| / k`),
//! so that a moderate disturbance pulls linearly, not quadratically. A barometer
//! rejected for `reset_after_s` in a row has changed for good (a door closed, the
//! drone flew into another room): the offset is anchored afresh.

mod model;
mod window;

pub use model::BaroHeight;
pub use window::{HeightWindows, WindowMean};

use crate::estimator::{EstimatorBlocks, EstimatorWarning, SensorStage, StageContext, StageReport};
use eskf::{BlockId, BlockKind, Filter, Result, Time};
use nalgebra::{DMatrix, RowVector3};
use sensors::baro::{height_m, SEA_LEVEL_PA};
use sensors::BaroSample;
use serde::{Deserialize, Serialize};

/// `[barometer]`: the barometer's noise and how robust its update is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BarometerConfig {
    /// Fuse the barometer when the recording has one. Default true.
    pub enabled: bool,
    /// Floor of the white noise learnt from the samples, m. Default 0.05 (a good MEMS
    /// barometer's, e.g. the BMP388's 0.5 Pa at its highest oversampling, is 0.04 m).
    pub sigma_m: f64,
    /// Samples are fused as means over this long, s. Default 0.2.
    pub window_s: f64,
    /// σ of what a window's samples share and does not average away, m. Default 0.1.
    pub correlated_sigma_m: f64,
    /// Random walk of the offset, m/√s. Default 0.02 (0.15 m in a minute): weather
    /// and the sensor's warming move a MEMS barometer's reference by decimetres over minutes.
    pub offset_drift_m_per_sqrt_s: f64,
    /// Innovations beyond this many σ are down-weighted (Huber). Default 2.
    pub huber_k: f64,
    /// χ²₁ probability of the gate. Default 0.9999 (3.9 σ).
    pub gate_probability: f64,
    /// Consecutive rejections for this long re-anchor the offset, s. Default 2.
    pub reset_after_s: f64,
}

impl Default for BarometerConfig {
    fn default() -> Self {
        BarometerConfig {
            enabled: true,
            sigma_m: 0.05,
            window_s: 0.2,
            correlated_sigma_m: 0.1,
            offset_drift_m_per_sqrt_s: 0.02,
            huber_k: 2.0,
            gate_probability: 0.9999,
            reset_after_s: 2.0,
        }
    }
}

/// The barometer stage.
#[derive(Clone, Debug)]
pub struct BarometerStage {
    config: BarometerConfig,
    /// The offset block, once the first sample anchored it.
    offset: Option<BlockId<f64>>,
    /// The previous sample's time (the offset's random walk runs from it).
    last_t: Option<Time>,
    /// The first of the current run of rejected samples.
    rejected_since: Option<Time>,
    windows: HeightWindows,
}

impl BarometerStage {
    pub fn new(config: BarometerConfig) -> Self {
        BarometerStage { config, offset: None, last_t: None, rejected_since: None, windows: HeightWindows::default() }
    }

    /// The offset block (`None` before the first sample).
    pub fn offset(&self) -> Option<BlockId<f64>> {
        self.offset
    }

    /// Adds the offset block `b = h − p_z` from a window's mean `h` of σ `sigma`: its
    /// error is `−δp_z` plus the mean's noise (the lag is ignored: the vehicle rests or
    /// the window is short).
    fn anchor(&mut self, filter: &mut Filter, blocks: &EstimatorBlocks, h: f64, sigma: f64) -> Result<BlockId<f64>> {
        if let Some(old) = self.offset.take() {
            filter.remove(old)?;
        }
        let position = blocks.imu.position;
        let b = h - filter.state().get(position)?.z;
        let jacobian = DMatrix::from_row_slice(1, 3, RowVector3::new(0.0, 0.0, -1.0).as_slice());
        let noise = DMatrix::from_element(1, 1, sigma * sigma);
        let g = DMatrix::identity(1, 1);
        let id = filter.augment(
            "barometer offset",
            BlockKind::Augmented,
            b,
            &[(position.into(), jacobian)],
            Some((&g, &noise)),
        )?;
        self.offset = Some(id);
        self.rejected_since = None;
        self.windows.restart();
        Ok(id)
    }

    /// The offset's random walk since the previous sample.
    fn drift(&mut self, filter: &mut Filter, offset: BlockId<f64>, t: Time) -> Result<()> {
        if let Some(last) = self.last_t {
            let dt = t.seconds_since(last).max(0.0);
            let q = self.config.offset_drift_m_per_sqrt_s.powi(2) * dt;
            if q > 0.0 {
                filter.add_noise(offset, &DMatrix::from_element(1, 1, q))?;
            }
        }
        Ok(())
    }

    /// σ of a mean of `samples`: the learnt white noise averaged, the shared part not.
    fn window_sigma(&self, samples: usize) -> f64 {
        let white = self.windows.white_sigma().unwrap_or(0.0).max(self.config.sigma_m);
        (white * white / samples.max(1) as f64 + self.config.correlated_sigma_m.powi(2)).sqrt()
    }

    /// The innovation normalised by its predicted σ, `ν / √(H P Hᵀ + σ²)`.
    fn normalised_innovation(filter: &mut Filter, model: &BaroHeight) -> Result<f64> {
        let nu = model.height - model.predict(filter.state())?;
        let p = filter.covariance_of(&[model.position.into(), model.velocity.into(), model.offset.into()])?;
        let h = nalgebra::DVector::from_vec(vec![0.0, 0.0, 1.0, 0.0, 0.0, -model.lag_s, 1.0]);
        let s = (h.transpose() * p * &h)[(0, 0)] + model.sigma * model.sigma;
        Ok(nu / s.sqrt())
    }

    /// Updates with `model` unless its innovation `z` fails the gate; Huber beyond `k`.
    fn robust_update(
        &mut self,
        ctx: &mut StageContext,
        mut model: BaroHeight,
        t: Time,
        report: &mut StageReport,
    ) -> Result<()> {
        let c = &self.config;
        let z = Self::normalised_innovation(ctx.filter, &model)?;
        report.set("height_m", model.height);
        report.set("predicted_m", model.predict(ctx.filter.state())?);
        report.set("innovation_sigma", z);
        report.set("offset_m", *ctx.filter.state().get(model.offset)?);
        if z * z > eskf::chi2::quantile_cached(c.gate_probability, 1) {
            report.updates.rejected += 1;
            let since = *self.rejected_since.get_or_insert(t);
            if t.seconds_since(since) >= c.reset_after_s {
                report.warnings.push(EstimatorWarning::BarometerReanchored { rejected_s: t.seconds_since(since) });
                self.anchor(ctx.filter, ctx.blocks, model.height, model.sigma)?;
            }
            return Ok(());
        }
        self.rejected_since = None;
        if z.abs() > c.huber_k {
            model.sigma *= (z.abs() / c.huber_k).sqrt();
        }
        ctx.filter.update(&model)?;
        report.updates.accepted += 1;
        Ok(())
    }
}

impl SensorStage for BarometerStage {
    type Sample = BaroSample;

    fn name(&self) -> &'static str {
        "barometer"
    }

    fn process(&mut self, ctx: &mut StageContext, sample: &BaroSample, report: &mut StageReport) -> Result<()> {
        let height = height_m(sample.pressure_pa, SEA_LEVEL_PA);
        if !height.is_finite() || sample.pressure_pa <= 0.0 {
            report.warnings.push(EstimatorWarning::BarometerSkipped { pressure_pa: sample.pressure_pa, t: sample.t });
            return Ok(());
        }
        if let Some(offset) = self.offset {
            self.drift(ctx.filter, offset, sample.t)?;
        }
        self.last_t = Some(sample.t);
        let Some(mean) = self.windows.push(sample.t.as_secs_f64(), height, self.config.window_s) else {
            return Ok(());
        };
        let sigma = self.window_sigma(mean.samples);
        let Some(offset) = self.offset else {
            return self.anchor(ctx.filter, ctx.blocks, mean.height, sigma).map(|_| ());
        };
        let model = BaroHeight {
            position: ctx.blocks.imu.position,
            velocity: ctx.blocks.imu.velocity,
            offset,
            height: mean.height,
            lag_s: mean.lag_s,
            sigma,
        };
        self.robust_update(ctx, model, sample.t, report)
    }
}
