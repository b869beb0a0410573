//! The public Jacobian checker: it passes correct models over random states and
//! rejects wrong or incomplete ones with a readable error.

use eskf::strategies::{random_filter, unit_quaternion, vector3, FilterSpec};
use eskf::{
    check_jacobians, check_manifold_laws, check_process_jacobian, so3, AnyBlockId, BlockId, CheckOptions, Filter,
    JacobianError, Linearization, MeasurementModel, ProcessModel, Result, State, Transition,
};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// A point p_B fixed in a body, seen from the world: z = R p_B + t. Jacobians from
/// R ⊞ δθ = R Exp(δθ): ∂z/∂δθ = −R [p_B]×, ∂z/∂δt = I. `wrong` flips the sign of the
/// rotation Jacobian; `forget_translation` leaves out the translation block.
struct BodyPoint {
    t: BlockId<Vector3<f64>>,
    r: BlockId<UnitQuaternion<f64>>,
    p_body: Vector3<f64>,
    z: Vector3<f64>,
    wrong: bool,
    forget_translation: bool,
}

impl MeasurementModel for BodyPoint {
    fn name(&self) -> &str {
        "body point"
    }
    fn linearize(&self, s: &State) -> Result<Linearization> {
        let (t, r) = (s.get(self.t)?, s.get(self.r)?);
        let mut lin = Linearization::new(3);
        lin.residual.copy_from(&(self.z - (r * self.p_body + t)));
        let mut h_r = -r.to_rotation_matrix().matrix() * so3::hat(&self.p_body);
        if self.wrong {
            h_r = -h_r;
        }
        lin.set_jacobian(self.r, 0, &h_r);
        if !self.forget_translation {
            lin.set_jacobian(self.t, 0, &Matrix3::identity());
        }
        for i in 0..3 {
            lin.set_variance(i, 0.01);
        }
        Ok(lin)
    }
}

fn filter_with_pose(
    t: Vector3<f64>,
    r: UnitQuaternion<f64>,
) -> (Filter, BlockId<Vector3<f64>>, BlockId<UnitQuaternion<f64>>) {
    let mut f = Filter::new();
    let tb = f.add_block("translation", t, &[1.0; 3]).unwrap();
    let rb = f.add_block("rotation", r, &[0.1; 3]).unwrap();
    (f, tb, rb)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(if std::env::var("CI").is_ok() { 64 } else { 512 }))]

    #[test]
    fn correct_model_passes_everywhere(t in vector3(10.0), r in unit_quaternion(), p in vector3(5.0)) {
        let (f, tb, rb) = filter_with_pose(t, r);
        let m = BodyPoint { t: tb, r: rb, p_body: p, z: Vector3::zeros(), wrong: false, forget_translation: false };
        let report = check_jacobians(&m, f.state(), &CheckOptions::default());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
    }

    #[test]
    fn so3_laws_hold(q in unit_quaternion(), d in vector3(1.0)) {
        prop_assert!(check_manifold_laws(&q, d.as_slice(), 1e-9).is_ok());
    }

    /// Random layouts with clones and landmarks: a model reading a clone and a
    /// landmark passes the checker, including the undeclared-block scan.
    #[test]
    fn models_over_random_layouts(rf in random_filter(FilterSpec { clones: 1..4, landmarks: 1..3, ..FilterSpec::default() })) {
        let clone = rf.clones.newest().unwrap();
        let (cp, cq) = (clone.block::<Vector3<f64>>(0), clone.block::<UnitQuaternion<f64>>(1));
        let l = rf.landmarks.ids()[0];
        let m = LandmarkInClone { p: cp, q: cq, l };
        let report = check_jacobians(&m, rf.filter.state(), &CheckOptions::default());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
    }
}

/// A landmark expressed in a clone's frame: z = Rᵀ (l − p).
struct LandmarkInClone {
    p: BlockId<Vector3<f64>>,
    q: BlockId<UnitQuaternion<f64>>,
    l: BlockId<Vector3<f64>>,
}

impl MeasurementModel for LandmarkInClone {
    fn name(&self) -> &str {
        "landmark in clone"
    }
    fn linearize(&self, s: &State) -> Result<Linearization> {
        let (p, q, l) = (s.get(self.p)?, s.get(self.q)?, s.get(self.l)?);
        let rt = q.to_rotation_matrix().matrix().transpose();
        let local = rt * (l - p);
        let mut lin = Linearization::new(3);
        lin.residual.copy_from(&(-local));
        lin.set_jacobian(self.p, 0, &(-rt));
        lin.set_jacobian(self.q, 0, &so3::hat(&local));
        lin.set_jacobian(self.l, 0, &rt);
        for i in 0..3 {
            lin.set_variance(i, 0.1);
        }
        Ok(lin)
    }
}

#[test]
fn wrong_jacobian_is_rejected_with_names_and_values() {
    let (f, tb, rb) = filter_with_pose(Vector3::new(1.0, 2.0, 3.0), UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3));
    let m = BodyPoint {
        t: tb,
        r: rb,
        p_body: Vector3::new(0.5, -1.0, 2.0),
        z: Vector3::zeros(),
        wrong: true,
        forget_translation: false,
    };
    let err = check_jacobians(&m, f.state(), &CheckOptions::default()).unwrap_err();
    match &err {
        JacobianError::Mismatch { model, block, analytic, numeric, .. } => {
            assert_eq!(model, "body point");
            assert_eq!(block, "rotation");
            assert!((analytic + numeric).abs() < 1e-6, "sign flipped: {analytic} vs {numeric}");
        }
        other => panic!("expected a mismatch, got {other}"),
    }
    let text = err.to_string();
    assert!(text.contains("model 'body point'") && text.contains("rotation["), "{text}");
}

#[test]
fn missing_block_is_reported_as_undeclared() {
    let (f, tb, rb) = filter_with_pose(Vector3::zeros(), UnitQuaternion::identity());
    let m =
        BodyPoint { t: tb, r: rb, p_body: Vector3::x(), z: Vector3::zeros(), wrong: false, forget_translation: true };
    let err = check_jacobians(&m, f.state(), &CheckOptions::default()).unwrap_err();
    assert!(matches!(&err, JacobianError::Undeclared { block, .. } if block == "translation"), "{err}");
}

/// Constant angular rate on SO(3): R ← R Exp(ω dt); Φ = Exp(−ω dt) (as a matrix).
struct Spin {
    r: BlockId<UnitQuaternion<f64>>,
    blocks: Vec<AnyBlockId>,
    wrong: bool,
}

impl ProcessModel for Spin {
    type Input = Vector3<f64>;
    fn name(&self) -> &str {
        "spin"
    }
    fn blocks(&self) -> &[AnyBlockId] {
        &self.blocks
    }
    fn propagate(&self, s: &mut State, w_dt: &Vector3<f64>, out: &mut Transition) -> Result<()> {
        let r = s.get_mut(self.r)?;
        *r *= so3::exp(w_dt);
        let step = if self.wrong { *w_dt } else { -w_dt };
        let phi = so3::exp(&step).to_rotation_matrix().into_inner();
        out.phi.copy_from(&phi);
        Ok(())
    }
}

#[test]
fn process_checker_accepts_right_and_rejects_wrong_transition() {
    let mut f = Filter::new();
    let r = f.add_block("attitude", UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0), &[0.1; 3]).unwrap();
    let w = Vector3::new(0.4, -0.3, 0.9);
    let good = Spin { r, blocks: vec![r.any()], wrong: false };
    check_process_jacobian(&good, f.state(), &w, &CheckOptions::default()).unwrap();
    let bad = Spin { wrong: true, ..good };
    let err = check_process_jacobian(&bad, f.state(), &w, &CheckOptions::default()).unwrap_err();
    assert!(matches!(err, JacobianError::Mismatch { .. }), "{err}");
}
