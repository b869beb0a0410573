//! The example filter's measurement model passes the framework's Jacobian checker
//! over random poses and lever arms: what every plug-in author writes for a model.

use crate::marker_position;

use eskf::strategies::{unit_quaternion, vector3};
use eskf::{check_jacobians, CheckOptions, Filter};
use marker_position::MarkerPosition;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(if std::env::var("CI").is_ok() { 64 } else { 512 }))]
    #[test]
    fn marker_model_jacobians(p in vector3(10.0), q in unit_quaternion(), lever in vector3(0.5), z in vector3(10.0)) {
        let mut filter = Filter::new();
        let position = filter.add_block("position", p, &[1.0; 3]).unwrap();
        let orientation = filter.add_block("orientation", q, &[0.1; 3]).unwrap();
        let _velocity = filter.add_block("velocity", z, &[1.0; 3]).unwrap(); // unread: the checker confirms it
        let model = MarkerPosition { position, orientation, lever_arm: lever, measured: z, sigma: 0.01 };
        let report = check_jacobians(&model, filter.state(), &CheckOptions::default());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
    }
}
