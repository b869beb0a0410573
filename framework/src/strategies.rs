//! proptest strategies for property tests of models built on the framework
//! (feature `proptest`).
//!
//! ```
//! use eskf::strategies::{random_filter, FilterSpec};
//! use proptest::test_runner::{Config, TestRunner};
//!
//! // In a test file this is a `proptest! { #[test] fn ... }` block.
//! let mut runner = TestRunner::new(Config::with_cases(8));
//! runner
//!     .run(&random_filter(FilterSpec::default()), |mut rf| {
//!         assert!(rf.filter.covariance().check().is_ok());
//!         Ok(())
//!     })
//!     .unwrap();
//! ```

use crate::{AnyBlockId, BlockId, CloneFifo, Filter, LandmarkPool, Time};
use faer::Mat;
use nalgebra::{DMatrix, UnitQuaternion, Vector2, Vector3};
use proptest::prelude::*;
use std::f64::consts::PI;

/// Unit vectors, uniform enough for testing (normalised cube samples, away from zero).
pub fn unit_vector3() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_filter("non-degenerate direction", |(x, y, z)| x * x + y * y + z * z > 1e-4)
        .prop_map(|(x, y, z)| Vector3::new(x, y, z).normalize())
}

/// Vectors with components in `[-scale, scale]`.
pub fn vector3(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-scale..scale, -scale..scale, -scale..scale).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// Rotations: random axis and angle, plus the special points where Jacobian bugs hide
/// (identity, near identity, 90 and 180 degree turns about the axes).
pub fn unit_quaternion() -> impl Strategy<Value = UnitQuaternion<f64>> {
    let random = (unit_vector3(), 0.0..PI).prop_map(|(axis, angle)| UnitQuaternion::from_scaled_axis(axis * angle));
    let special = prop_oneof![
        Just(UnitQuaternion::identity()),
        unit_vector3().prop_map(|a| UnitQuaternion::from_scaled_axis(a * 1e-9)),
        (0usize..3, prop_oneof![Just(0.5 * PI), Just(-0.5 * PI), Just(PI - 1e-6)]).prop_map(|(i, a)| {
            let mut v = Vector3::zeros();
            v[i] = a;
            UnitQuaternion::from_scaled_axis(v)
        }),
    ];
    prop_oneof![3 => random, 1 => special]
}

/// A symmetric positive definite n x n matrix `A Aᵀ + εI`.
pub fn spd_matrix(n: usize, scale: f64) -> impl Strategy<Value = DMatrix<f64>> {
    proptest::collection::vec(-1.0..1.0f64, n * n).prop_map(move |v| {
        let a = DMatrix::from_vec(n, n, v);
        (&a * a.transpose() + DMatrix::identity(n, n) * 0.1) * scale
    })
}

/// The shape of a random filter: how many blocks of each kind.
#[derive(Clone, Debug)]
pub struct FilterSpec {
    /// Fixed blocks, drawn among R^1, R^2, R^3 and SO(3).
    pub fixed_blocks: std::ops::Range<usize>,
    /// Clones of the first R^3 and SO(3) blocks (a pose).
    pub clones: std::ops::Range<usize>,
    /// Capacity of the clone FIFO.
    pub clone_capacity: usize,
    /// R^3 landmarks, correlated with the pose.
    pub landmarks: std::ops::Range<usize>,
    /// Also add one fixed parameter (not estimated) of each type.
    pub parameters: bool,
}

impl Default for FilterSpec {
    fn default() -> Self {
        FilterSpec { fixed_blocks: 0..5, clones: 0..5, clone_capacity: 4, landmarks: 0..4, parameters: true }
    }
}

/// A filter with a random layout, random values and a dense random covariance.
#[derive(Clone, Debug)]
pub struct RandomFilter {
    /// The filter, holding every block below.
    pub filter: Filter,
    /// The pose every clone copies: position and orientation.
    pub position: BlockId<Vector3<f64>>,
    /// The pose's orientation.
    pub orientation: BlockId<UnitQuaternion<f64>>,
    /// The other fixed blocks, in the order they were added.
    pub others: Vec<AnyBlockId>,
    /// Fixed parameters (not estimated), if requested.
    pub parameters: Vec<AnyBlockId>,
    /// The FIFO of pose clones.
    pub clones: CloneFifo,
    /// The R^3 landmarks, augmented from the pose with measurement noise.
    pub landmarks: LandmarkPool,
}

#[derive(Clone, Debug)]
enum Extra {
    R1(f64),
    R2(Vector2<f64>),
    R3(Vector3<f64>),
    So3(UnitQuaternion<f64>),
}

fn extra() -> impl Strategy<Value = Extra> {
    prop_oneof![
        (-5.0..5.0f64).prop_map(Extra::R1),
        (-5.0..5.0f64, -5.0..5.0f64).prop_map(|(a, b)| Extra::R2(Vector2::new(a, b))),
        vector3(5.0).prop_map(Extra::R3),
        unit_quaternion().prop_map(Extra::So3),
    ]
}

fn add_extra(f: &mut Filter, name: String, e: &Extra, estimated: bool) -> AnyBlockId {
    let r = match (e, estimated) {
        (Extra::R1(v), true) => f.add_block(name, *v, &[0.3]).map(|i| i.any()),
        (Extra::R2(v), true) => f.add_block(name, *v, &[0.3; 2]).map(|i| i.any()),
        (Extra::R3(v), true) => f.add_block(name, *v, &[0.3; 3]).map(|i| i.any()),
        (Extra::So3(v), true) => f.add_block(name, *v, &[0.1; 3]).map(|i| i.any()),
        (Extra::R1(v), false) => f.add_parameter(name, *v).map(|i| i.any()),
        (Extra::R2(v), false) => f.add_parameter(name, *v).map(|i| i.any()),
        (Extra::R3(v), false) => f.add_parameter(name, *v).map(|i| i.any()),
        (Extra::So3(v), false) => f.add_parameter(name, *v).map(|i| i.any()),
    };
    r.expect("valid random block")
}

/// Random filters of the given shape. The covariance is made dense (every block
/// correlated with every other) by a random full-state transition, and the
/// clones and landmarks are added through the real cloning and augmentation,
/// with random motion between clones.
pub fn random_filter(spec: FilterSpec) -> impl Strategy<Value = RandomFilter> {
    (
        vector3(5.0),
        unit_quaternion(),
        proptest::collection::vec(extra(), spec.fixed_blocks.clone()),
        proptest::collection::vec((vector3(0.5), vector3(0.3)), spec.clones.clone()),
        proptest::collection::vec(vector3(8.0), spec.landmarks.clone()),
        proptest::collection::vec(extra(), if spec.parameters { 4..5 } else { 0..1 }),
        any::<u64>(),
    )
        .prop_map(move |(p, q, extras, motions, lms, params, seed)| {
            let mut f = Filter::new();
            let position = f.add_block("position", p, &[0.5; 3]).expect("valid");
            let orientation = f.add_block("orientation", q, &[0.2; 3]).expect("valid");
            let others: Vec<AnyBlockId> =
                extras.iter().enumerate().map(|(i, e)| add_extra(&mut f, format!("block{i}"), e, true)).collect();
            let parameters: Vec<AnyBlockId> = if spec.parameters {
                params.iter().enumerate().map(|(i, e)| add_extra(&mut f, format!("param{i}"), e, false)).collect()
            } else {
                Vec::new()
            };
            densify(&mut f, seed);
            let mut clones = CloneFifo::new("clone", &[position.any(), orientation.any()], spec.clone_capacity);
            for (i, (dp, dth)) in motions.iter().enumerate() {
                clones.push(&mut f, Time::from_nanos(i as i64 * 66_666_667)).expect("clone");
                let s = f.state_mut();
                let newp = s.get(position).expect("exists") + dp;
                s.set(position, newp).expect("finite");
                let newq = s.get(orientation).expect("exists") * UnitQuaternion::from_scaled_axis(*dth);
                s.set(orientation, newq).expect("finite");
                densify(&mut f, seed.wrapping_add(i as u64 + 1));
            }
            let mut landmarks = LandmarkPool::new("landmark", spec.landmarks.end.max(1));
            for l in &lms {
                // A landmark seen from the pose: l = p + R m, with noise on m.
                let s = f.state();
                let (pv, qv) = (*s.get(position).expect("exists"), *s.get(orientation).expect("exists"));
                let m = qv.inverse() * (l - pv);
                let r = qv.to_rotation_matrix().into_inner();
                let jp = DMatrix::identity(3, 3);
                let jq = DMatrix::from_column_slice(3, 3, (-r * crate::so3::hat(&m)).as_slice());
                let g = DMatrix::from_column_slice(3, 3, r.as_slice());
                let noise = DMatrix::identity(3, 3) * 0.01;
                landmarks
                    .insert(&mut f, *l, &[(position.any(), jp), (orientation.any(), jq)], Some((&g, &noise)), ())
                    .expect("room in the pool");
            }
            RandomFilter { filter: f, position, orientation, others, parameters, clones, landmarks }
        })
}

/// Correlates every estimated block with every other by a random full-state transition.
fn densify(f: &mut Filter, seed: u64) {
    let n = f.state().dim();
    let mut rng = SplitMix(seed);
    let phi = Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 } + 0.1 * rng.uniform());
    let q = Mat::from_fn(n, n, |i, j| if i == j { 1e-3 } else { 0.0 });
    let index: Vec<usize> = (0..n).collect();
    f.covariance_mut().propagate(&index, phi.as_ref(), q.as_ref()).expect("square transition");
}

/// A tiny deterministic generator (SplitMix64) for values that need no shrinking.
struct SplitMix(u64);

impl SplitMix {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
