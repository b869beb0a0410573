//! The IMU as a framework process model: five blocks (position, orientation,
//! velocity, accelerometer bias, gyroscope bias) moved by strapdown integration
//! between two samples, with Φ and Q from [`propagate`](super::propagate).

use super::{propagate, ImuInit, ImuNoise, ImuState};
use crate::data::ImuSample;
use eskf::{AnyBlockId, BlockId, Filter, ProcessModel, Result, So3, State, Transition};
use nalgebra::{DMatrix, Vector3};

/// Handles of the IMU blocks in a filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImuBlocks {
    /// World-frame position of the IMU, m.
    pub position: BlockId<Vector3<f64>>,
    /// R_WI.
    pub orientation: BlockId<So3>,
    /// World-frame velocity, m/s.
    pub velocity: BlockId<Vector3<f64>>,
    pub accel_bias: BlockId<Vector3<f64>>,
    pub gyro_bias: BlockId<Vector3<f64>>,
}

impl ImuBlocks {
    /// Adds the five blocks to `filter` with the initial state and its joint covariance.
    pub fn add_to(filter: &mut Filter, init: &ImuInit) -> Result<ImuBlocks> {
        let s = &init.state;
        let blocks = ImuBlocks {
            position: filter.add_parameter("position", s.p)?,
            orientation: filter.add_parameter("orientation", s.q)?,
            velocity: filter.add_parameter("velocity", s.v)?,
            accel_bias: filter.add_parameter("accel_bias", s.b_a)?,
            gyro_bias: filter.add_parameter("gyro_bias", s.b_g)?,
        };
        let cov = DMatrix::from_fn(15, 15, |i, j| init.covariance[(i, j)]);
        filter.start_estimating_jointly(&blocks.all(), &cov)?;
        Ok(blocks)
    }

    /// The blocks in the IMU error order [p, θ, v, b_a, b_g].
    pub fn all(&self) -> [AnyBlockId; 5] {
        [self.position.any(), self.orientation.any(), self.velocity.any(), self.accel_bias.any(), self.gyro_bias.any()]
    }

    /// The nominal IMU state held by these blocks.
    pub fn read(&self, state: &State) -> Result<ImuState> {
        Ok(ImuState {
            p: *state.get(self.position)?,
            q: *state.get(self.orientation)?,
            v: *state.get(self.velocity)?,
            b_a: *state.get(self.accel_bias)?,
            b_g: *state.get(self.gyro_bias)?,
        })
    }

    /// Writes a nominal IMU state into these blocks (covariance untouched).
    pub fn write(&self, state: &mut State, s: &ImuState) -> Result<()> {
        *state.get_mut(self.position)? = s.p;
        *state.get_mut(self.orientation)? = s.q;
        *state.get_mut(self.velocity)? = s.v;
        *state.get_mut(self.accel_bias)? = s.b_a;
        *state.get_mut(self.gyro_bias)? = s.b_g;
        Ok(())
    }
}

/// Two consecutive IMU samples: one propagation step runs from `from.t` to `to.t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuInterval {
    pub from: ImuSample,
    pub to: ImuSample,
}

/// The IMU process model over [`ImuBlocks`].
#[derive(Clone, Debug)]
pub struct ImuProcessModel {
    pub blocks: ImuBlocks,
    pub noise: ImuNoise,
    order: [AnyBlockId; 5],
}

impl ImuProcessModel {
    pub fn new(blocks: ImuBlocks, noise: ImuNoise) -> Self {
        ImuProcessModel { blocks, noise, order: blocks.all() }
    }
}

impl ProcessModel for ImuProcessModel {
    type Input = ImuInterval;

    fn name(&self) -> &str {
        "imu"
    }

    fn blocks(&self) -> &[AnyBlockId] {
        &self.order
    }

    fn propagate(&self, state: &mut State, step: &ImuInterval, out: &mut Transition) -> Result<()> {
        if step.to.t <= step.from.t {
            return Err(eskf::FilterError::model(
                "imu",
                format!("interval from {} to {} is not positive", step.from.t, step.to.t),
            ));
        }
        let nominal = self.blocks.read(state)?;
        let prop = propagate(&nominal, &step.from, &step.to, &self.noise);
        self.blocks.write(state, &prop.state)?;
        out.phi.copy_from(&prop.phi);
        out.q.copy_from(&prop.q);
        Ok(())
    }
}
