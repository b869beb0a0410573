//! Held directions (framework/src/held.rs): while held, the updates neither move a block
//! along them nor learn about them; the rest of the update is the one with the block's
//! Jacobian projected; released, the updates inform them again.

use eskf::{Filter, Linearization, MeasurementModel, Result, State};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// `z = a + b + n`, `n ~ N(0, σ² I)`: every direction of both blocks informed.
struct Sum {
    a: eskf::BlockId<Vector3<f64>>,
    b: eskf::BlockId<Vector3<f64>>,
    z: Vector3<f64>,
    jacobian_a: Matrix3<f64>,
}

impl MeasurementModel for Sum {
    fn name(&self) -> &str {
        "sum"
    }
    fn linearize(&self, state: &State) -> Result<Linearization> {
        let mut lin = Linearization::new(3);
        lin.residual.copy_from(&(self.z - state.get(self.a)? - state.get(self.b)?));
        lin.set_jacobian(self.a, 0, &self.jacobian_a);
        lin.set_jacobian(self.b, 0, &Matrix3::identity());
        lin.set_noise_block(0, &(Matrix3::identity() * 0.01));
        Ok(lin)
    }
}

fn filter() -> (Filter, Sum) {
    let mut f = Filter::new();
    let a = f.add_block("a", Vector3::zeros(), &[1.0, 1.0, 1.0]).unwrap();
    let b = f.add_block("b", Vector3::zeros(), &[0.5, 0.5, 0.5]).unwrap();
    (f, Sum { a, b, z: Vector3::new(1.0, 2.0, 3.0), jacobian_a: Matrix3::identity() })
}

#[test]
fn a_held_direction_is_neither_moved_nor_learnt_and_the_rest_is_the_projected_update() {
    let (mut held, model) = filter();
    let axis = Vector3::new(0.0, 0.6, 0.8);
    held.hold_directions(model.a, &DMatrix::from_column_slice(3, 1, axis.as_slice())).unwrap();
    assert_eq!(held.held_directions(), vec![(model.a.into(), 1)]);
    let before = held.covariance_of(&[model.a.into()]).unwrap();
    held.update_with(&model, eskf::Gating::Off).unwrap();
    let a = *held.state().get(model.a).unwrap();
    let p = held.covariance_of(&[model.a.into()]).unwrap();
    let n = DMatrix::from_column_slice(3, 1, axis.as_slice());
    assert!(a.dot(&axis).abs() < 1e-12, "moved along the held axis: {a}");
    assert!(((n.transpose() * &p * &n)[(0, 0)] - (n.transpose() * &before * &n)[(0, 0)]).abs() < 1e-12);
    assert!(a.x.abs() > 0.1, "the other directions are informed: {a}");

    // The same as the update with the Jacobian projected by hand.
    let (mut reference, mut projected) = filter();
    projected.jacobian_a = Matrix3::identity() - axis * axis.transpose();
    reference.update_with(&projected, eskf::Gating::Off).unwrap();
    let all = [model.a.into(), model.b.into()];
    assert!((held.covariance_of(&all).unwrap() - reference.covariance_of(&all).unwrap()).amax() < 1e-12);
    assert!((a - *reference.state().get(model.a).unwrap()).amax() < 1e-12);

    // Released, the next update informs the axis.
    held.release_held_directions();
    assert!(held.held_directions().is_empty());
    held.update_with(&model, eskf::Gating::Off).unwrap();
    assert!(held.state().get(model.a).unwrap().dot(&axis).abs() > 0.1);
}

#[test]
fn holding_every_direction_leaves_the_block_alone() {
    let (mut f, model) = filter();
    f.hold_directions(model.a, &DMatrix::identity(3, 3)).unwrap();
    f.update_with(&model, eskf::Gating::Off).unwrap();
    assert_eq!(*f.state().get(model.a).unwrap(), Vector3::zeros());
    assert!((f.covariance_of(&[model.a.into()]).unwrap() - DMatrix::identity(3, 3)).amax() < 1e-12);
    assert!(f.state().get(model.b).unwrap().norm() > 0.5, "the other block still learns");
}

#[test]
fn bad_directions_are_errors() {
    let (mut f, model) = filter();
    assert!(f.hold_directions(model.a, &DMatrix::zeros(2, 1)).is_err(), "wrong DOF");
    assert!(f.hold_directions(model.a, &DMatrix::zeros(3, 0)).is_err(), "no direction");
    assert!(f.hold_directions(model.a, &DMatrix::from_element(3, 2, 1.0)).is_err(), "dependent");
    assert!(f.hold_directions(model.a, &DMatrix::from_element(3, 1, f64::NAN)).is_err(), "not finite");
    let fixed = f.add_parameter("fixed", Vector3::zeros()).unwrap();
    assert!(f.hold_directions(fixed, &DMatrix::identity(3, 3)).is_err(), "a fixed parameter");
    assert!(f.held_directions().is_empty());
}
