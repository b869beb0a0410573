//! Chi-squared gating: whole and per-group, with the statistics it reports.

use eskf::{BlockId, Filter, Gating, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix1x3, Vector3};

/// Independent scalar readings of the components of a 3-vector, one row each.
struct Components {
    x: BlockId<Vector3<f64>>,
    z: Vec<(usize, f64)>,
    sigma: f64,
}

impl MeasurementModel for Components {
    fn name(&self) -> &str {
        "components"
    }
    fn linearize(&self, s: &State) -> Result<Linearization> {
        let x = s.get(self.x)?;
        let mut lin = Linearization::with_groups_of(self.z.len(), 1);
        for (row, &(axis, z)) in self.z.iter().enumerate() {
            lin.residual[row] = z - x[axis];
            let mut h = Matrix1x3::zeros();
            h[axis] = 1.0;
            lin.set_jacobian(self.x, row, &h);
            lin.set_variance(row, self.sigma * self.sigma);
        }
        Ok(lin)
    }
}

#[test]
fn per_group_gating_rejects_only_the_outlier() {
    let mut f = Filter::new();
    let x = f.add_block("x", Vector3::zeros(), &[1.0; 3]).unwrap();
    let m = Components { x, z: vec![(0, 0.3), (1, -0.2), (2, 25.0)], sigma: 0.1 };
    let report = f.update_with(&m, Gating::PerGroup { probability: 0.99 }).unwrap();
    assert_eq!(report.groups.len(), 3);
    assert_eq!(report.accepted_rows, 2);
    let outlier = &report.groups[2];
    assert!(!outlier.accepted);
    // S = 1 + 0.01 for a unit prior and 0.1 sigma: statistic = 25² / 1.01.
    assert!((outlier.statistic - 625.0 / 1.01).abs() < 1e-9);
    assert!((outlier.threshold - 6.634_896_601_021_214).abs() < 1e-6);
    let v = f.state().get(x).unwrap();
    assert!(v[2] == 0.0 && v[0] > 0.29, "outlier not applied, inliers applied: {v}");
}

#[test]
fn whole_gating_rejects_everything_or_nothing() {
    let mut f = Filter::new();
    let x = f.add_block("x", Vector3::zeros(), &[1.0; 3]).unwrap();
    let m = Components { x, z: vec![(0, 0.3), (2, 25.0)], sigma: 0.1 };
    let report = f.update_with(&m, Gating::Whole { probability: 0.99 }).unwrap();
    assert!(!report.applied && report.rejected_groups() == 1);
    assert_eq!(f.state().get(x).unwrap(), &Vector3::zeros());
    let report = f.update_with(&m, Gating::Off).unwrap();
    assert!(report.applied && report.accepted_rows == 2);
}

/// After an event the model does not know, a gate rejects every reading that reports it;
/// `add_noise` on the block makes the reading plausible again without touching the
/// cross-covariances.
#[test]
fn added_noise_lets_a_locked_out_reading_through() {
    let mut f = Filter::new();
    let x = f.add_block("x", Vector3::zeros(), &[0.01; 3]).unwrap();
    let y = f.add_block("y", Vector3::zeros(), &[1.0; 3]).unwrap();
    let m = Components { x, z: vec![(0, 1.0)], sigma: 0.01 };
    let report = f.update_with(&m, Gating::Whole { probability: 0.99 }).unwrap();
    assert_eq!(report.accepted_rows, 0, "1 m off a 1 cm sigma: rejected");
    let before = f.covariance_of(&[x.into(), y.into()]).unwrap();
    f.add_noise(x, &nalgebra::DMatrix::identity(3, 3)).unwrap();
    let after = f.covariance_of(&[x.into(), y.into()]).unwrap();
    for i in 0..6 {
        for j in 0..6 {
            let added = if i == j && i < 3 { 1.0 } else { 0.0 };
            assert!((after[(i, j)] - before[(i, j)] - added).abs() < 1e-12, "({i}, {j})");
        }
    }
    let report = f.update_with(&m, Gating::Whole { probability: 0.99 }).unwrap();
    assert_eq!(report.accepted_rows, 1);
    assert!((f.state().get(x).unwrap().x - 1.0).abs() < 0.01);
    // Wrong sizes, asymmetric or indefinite noise, and fixed parameters are errors.
    assert!(f.add_noise(x, &nalgebra::DMatrix::identity(2, 2)).is_err());
    assert!(f
        .add_noise(x, &nalgebra::DMatrix::from_row_slice(3, 3, &[1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]))
        .is_err());
    assert!(f.add_noise(x, &(-nalgebra::DMatrix::identity(3, 3))).is_err());
    let p = f.add_parameter("p", Vector3::zeros()).unwrap();
    assert!(f.add_noise(p, &nalgebra::DMatrix::identity(3, 3)).is_err());
}

#[test]
fn a_probability_outside_zero_to_one_is_an_error_naming_the_model_not_an_open_gate() {
    assert_eq!(Gating::whole(0.99), Ok(Gating::Whole { probability: 0.99 }));
    assert_eq!(Gating::per_group(1.0), Ok(Gating::PerGroup { probability: 1.0 }));
    for p in [99.0, 0.0, -0.5, f64::NAN] {
        assert!(Gating::whole(p).is_err() && Gating::per_group(p).is_err(), "{p}");
    }
    let mut f = Filter::new();
    let x = f.add_block("x", Vector3::zeros(), &[1.0; 3]).unwrap();
    let m = Components { x, z: vec![(0, 0.3)], sigma: 0.1 };
    let e = f.update_with(&m, Gating::Whole { probability: 99.0 }).unwrap_err();
    assert!(e.to_string().contains("components") && e.to_string().contains("99"), "{e}");
    assert_eq!(f.state().get(x).unwrap(), &Vector3::zeros(), "nothing applied");
}
