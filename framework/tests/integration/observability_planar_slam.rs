//! A planar robot (position, heading) with landmarks, odometry propagation and
//! range-bearing measurements in the robot frame. Global translation and heading
//! are unobservable, and the standard EKF, linearised at changing estimates, is
//! known to gain spurious heading information and become inconsistent (Huang,
//! Mourikis, Roumeliotis 2010). Over a seeded Monte Carlo the unconstrained filter's
//! heading variance falls below its prior and its NEES is too high; with the
//! observability constraint neither happens.

use eskf::{
    AnyBlockId, BlockId, BlockKind, Filter, Gating, Linearization, MeasurementModel, ProcessModel, Result, State,
    Transition,
};
use nalgebra::{DMatrix, Matrix2, Matrix2x1, Matrix3, Vector2, Vector3};

const RUNS: u64 = 40;
const STEPS: usize = 150;
const PRIOR_SIGMAS: [f64; 3] = [0.05, 0.05, 0.05]; // x, y [m], heading [rad]
const ODOMETRY_SIGMAS: [f64; 3] = [0.02, 0.02, 0.01]; // per step, body frame
const RANGE_SIGMA: f64 = 0.05;
const BEARING_SIGMA: f64 = 0.02;

fn rot(th: f64) -> Matrix2<f64> {
    Matrix2::new(th.cos(), -th.sin(), th.sin(), th.cos())
}

/// `J = [0 −1; 1 0]`: `d R(θ)/dθ = J R(θ)`.
fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}

/// Odometry: the measured body-frame motion `(dx, dy, dθ)` of one step.
struct Odometry {
    p: BlockId<Vector2<f64>>,
    th: BlockId<f64>,
    blocks: [AnyBlockId; 2],
}

impl ProcessModel for Odometry {
    type Input = Vector3<f64>;
    fn name(&self) -> &str {
        "odometry"
    }
    fn blocks(&self) -> &[AnyBlockId] {
        &self.blocks
    }
    fn propagate(&self, s: &mut State, u: &Vector3<f64>, out: &mut Transition) -> Result<()> {
        let r = rot(*s.get(self.th)?);
        let d = r * u.xy();
        *s.get_mut(self.p)? += d;
        *s.get_mut(self.th)? += u.z;
        let jd = perp(d);
        out.phi = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, jd.x, 0.0, 1.0, jd.y, 0.0, 0.0, 1.0]);
        let mut g = Matrix3::identity();
        g.fixed_view_mut::<2, 2>(0, 0).copy_from(&r);
        let q = Matrix3::from_diagonal(&Vector3::from(ODOMETRY_SIGMAS.map(|v| v * v)));
        out.q = DMatrix::from_column_slice(3, 3, (g * q * g.transpose()).as_slice());
        Ok(())
    }
}

/// Range and bearing of a landmark in the robot frame.
fn range_bearing(p: Vector2<f64>, th: f64, l: Vector2<f64>) -> Vector2<f64> {
    let d = rot(th).transpose() * (l - p);
    Vector2::new(d.norm(), d.y.atan2(d.x))
}

/// One range-bearing pair per seen landmark.
struct Sightings<'a> {
    p: BlockId<Vector2<f64>>,
    th: BlockId<f64>,
    seen: &'a [(BlockId<Vector2<f64>>, Vector2<f64>)],
}

impl MeasurementModel for Sightings<'_> {
    fn name(&self) -> &str {
        "range-bearing"
    }
    fn linearize(&self, s: &State) -> Result<Linearization> {
        let (p, th) = (*s.get(self.p)?, *s.get(self.th)?);
        let rt = rot(th).transpose();
        let mut lin = Linearization::with_groups_of(2 * self.seen.len(), 2);
        for (i, (id, z)) in self.seen.iter().enumerate() {
            let d = rt * (s.get(*id)? - p);
            let predicted = range_bearing(p, th, *s.get(*id)?);
            lin.residual[2 * i] = z.x - predicted.x;
            lin.residual[2 * i + 1] = wrap(z.y - predicted.y);
            let r2 = d.norm_squared();
            let a = Matrix2::new(d.x / r2.sqrt(), d.y / r2.sqrt(), -d.y / r2, d.x / r2);
            lin.set_jacobian(*id, 2 * i, &(a * rt));
            lin.set_jacobian(self.p, 2 * i, &(-a * rt));
            let h_th: Matrix2x1<f64> = a * -perp(d);
            lin.set_jacobian(self.th, 2 * i, &h_th);
            lin.set_variance(2 * i, RANGE_SIGMA * RANGE_SIGMA);
            lin.set_variance(2 * i + 1, BEARING_SIGMA * BEARING_SIGMA);
        }
        Ok(lin)
    }
    fn gating(&self) -> Gating {
        Gating::Off
    }
}

/// SplitMix64 with Box-Muller: deterministic and dependency-free.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * self.uniform()).cos()
    }
}

/// Landmarks around a circular path of radius 3 m centred at (0, 3).
fn landmarks() -> Vec<Vector2<f64>> {
    (0..8).map(|i| Vector2::new(0.0, 3.0) + rot(i as f64 * 0.785 + 0.2) * Vector2::new(5.0, 0.0)).collect()
}

/// Per step, averaged over the runs: heading variance and robot-pose NEES.
struct Statistics {
    heading_variance: Vec<f64>,
    nees: Vec<f64>,
}

/// The unobservable directions at a robot pose: x and y translation, and a rotation
/// about the origin (`δp = J p δα`, `δθ = δα`).
fn gauge(p: Vector2<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let jp = perp(p);
    (DMatrix::from_row_slice(2, 3, &[1.0, 0.0, jp.x, 0.0, 1.0, jp.y]), DMatrix::from_row_slice(1, 3, &[0.0, 0.0, 1.0]))
}

fn one_run(seed: u64, constrained: bool, stats: &mut Statistics) {
    let mut rng = Rng(seed);
    let mut f = Filter::new();
    let p = f.add_block("p", Vector2::zeros(), &PRIOR_SIGMAS[..2]).unwrap();
    let th = f.add_block("heading", 0.0, &PRIOR_SIGMAS[2..]).unwrap();
    if constrained {
        let (np, nth) = gauge(Vector2::zeros());
        f.set_unobservable_directions(&[(p.any(), np), (th.any(), nth)]).unwrap();
    }
    // The truth is drawn from the prior around the estimate.
    let mut tp = Vector2::new(PRIOR_SIGMAS[0] * rng.normal(), PRIOR_SIGMAS[1] * rng.normal());
    let mut tth = PRIOR_SIGMAS[2] * rng.normal();
    let truth = landmarks();
    let sense = |rng: &mut Rng, tp: Vector2<f64>, tth: f64| -> Vec<Vector2<f64>> {
        truth
            .iter()
            .map(|l| {
                range_bearing(tp, tth, *l) + Vector2::new(RANGE_SIGMA * rng.normal(), BEARING_SIGMA * rng.normal())
            })
            .collect()
    };
    // Landmarks initialised from the first sighting: l = p + R(θ) m(z).
    let noise = DMatrix::from_diagonal(&nalgebra::dvector![RANGE_SIGMA.powi(2), BEARING_SIGMA.powi(2)]);
    let ids: Vec<BlockId<Vector2<f64>>> = sense(&mut rng, tp, tth)
        .iter()
        .enumerate()
        .map(|(i, z)| {
            let (pv, thv) = (*f.state().get(p).unwrap(), *f.state().get(th).unwrap());
            let dir = Vector2::new(z.y.cos(), z.y.sin());
            let m = dir * z.x;
            let r = rot(thv);
            let jth = DMatrix::from_column_slice(2, 1, perp(r * m).as_slice());
            let g = DMatrix::from_column_slice(2, 2, (r * Matrix2::from_columns(&[dir, perp(dir) * z.x])).as_slice());
            let jacobians = [(p.any(), DMatrix::identity(2, 2)), (th.any(), jth)];
            f.augment(format!("l{i}"), BlockKind::Landmark, pv + r * m, &jacobians, Some((&g, &noise))).unwrap()
        })
        .collect();
    let odometry = Odometry { p, th, blocks: [p.any(), th.any()] };
    let motion = Vector3::new(0.3, 0.0, 0.1);
    for step in 0..STEPS {
        tp += rot(tth) * motion.xy();
        tth += motion.z;
        let measured = motion + Vector3::from_fn(|i, _| ODOMETRY_SIGMAS[i] * rng.normal());
        f.propagate(&odometry, &measured).unwrap();
        let seen: Vec<_> = ids.iter().copied().zip(sense(&mut rng, tp, tth)).collect();
        f.update(&Sightings { p, th, seen: &seen }).unwrap();

        let cov = f.covariance_of(&[p.any(), th.any()]).unwrap();
        let e = Vector3::new(
            tp.x - f.state().get(p).unwrap().x,
            tp.y - f.state().get(p).unwrap().y,
            wrap(tth - f.state().get(th).unwrap()),
        );
        let cov3 = Matrix3::from_fn(|i, j| cov[(i, j)]);
        stats.nees[step] += (e.transpose() * cov3.try_inverse().unwrap() * e)[0] / RUNS as f64;
        stats.heading_variance[step] += cov3[(2, 2)] / RUNS as f64;
    }
}

fn monte_carlo(constrained: bool) -> Statistics {
    let mut stats = Statistics { heading_variance: vec![0.0; STEPS], nees: vec![0.0; STEPS] };
    for run in 0..RUNS {
        one_run(1000 + run, constrained, &mut stats);
    }
    stats
}

#[test]
fn the_constraint_keeps_heading_uncertainty_and_consistency() {
    let prior = PRIOR_SIGMAS[2].powi(2);
    // The average NEES of RUNS runs is χ²(3 RUNS) / RUNS when consistent.
    let bound = eskf::chi2::quantile(0.975, 3 * RUNS as usize) / RUNS as f64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let standard = monte_carlo(false);
    let oc = monte_carlo(true);
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!(
        "heading variance / prior: standard min {:.3} last {:.3}, constrained min {:.3} last {:.3}",
        min(&standard.heading_variance) / prior,
        standard.heading_variance[STEPS - 1] / prior,
        min(&oc.heading_variance) / prior,
        oc.heading_variance[STEPS - 1] / prior
    );
    eprintln!(
        "NEES (3 DOF, bound {bound:.2}): standard mean {:.2} last {:.2}, constrained mean {:.2} last {:.2}",
        mean(&standard.nees),
        standard.nees[STEPS - 1],
        mean(&oc.nees),
        oc.nees[STEPS - 1]
    );
    assert!(min(&standard.heading_variance) < 0.5 * prior, "the standard EKF should gain spurious heading information");
    assert!(mean(&standard.nees) > bound, "the standard EKF should be overconfident");
    assert!(min(&oc.heading_variance) >= prior * (1.0 - 1e-9), "heading information gained from relative measurements");
    assert!(mean(&oc.nees) < bound, "the constrained filter should be consistent");
}
