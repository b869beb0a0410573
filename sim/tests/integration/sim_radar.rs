//! The radar model against the truth: noise-free detections are exact, limits hold,
//! clutter and caps stay within bounds, aliasing wraps.

use nalgebra::Vector3;
use proptest::prelude::*;
use rio_sim::{simulate, wrap_doppler, RadarConfig, Scenario, SimConfig, Simulation};

fn cases() -> u32 {
    if std::env::var("CI").is_ok() {
        16
    } else {
        128
    }
}

/// A short random flight (about 20 s) with `radar` settings.
fn short_flight(seed: u64, radar: RadarConfig) -> Simulation {
    let mut cfg = SimConfig::scenario(Scenario::Random, seed);
    cfg.random_flight.flight_s = 12.0;
    cfg.radar = radar;
    simulate(&cfg).expect("valid config")
}

fn noise_free() -> RadarConfig {
    RadarConfig { noise_free: true, ..RadarConfig::default() }
}

#[test]
fn noise_free_points_are_the_scatterers_seen_through_the_true_pose() {
    let sim = short_flight(3, noise_free());
    let mut checked = 0;
    for (scan, truth) in sim.scans.iter().zip(&sim.scan_truth) {
        assert_eq!(scan.t, truth.t);
        // The true pose from the ground truth (same instants as the IMU) and the extrinsics.
        let k = sim.ground_truth.iter().position(|p| p.t >= scan.t).unwrap();
        let gt = &sim.ground_truth[k];
        let close = gt.t == scan.t;
        for (p, pt) in scan.points.iter().zip(&truth.points) {
            let Some(id) = pt.scatterer else { continue };
            let s = &sim.world.scatterers[id as usize];
            let expect = truth.world_from_radar.inverse_transform_point(&s.position.into()).coords;
            assert!((p.position - expect).norm() < 1e-9, "position {} vs {}", p.position, expect);
            // Through the ground-truth pose and extrinsics when a pose has the scan's stamp.
            if close {
                let p_imu = gt.orientation.inverse_transform_vector(&(s.position - gt.position));
                let p_radar = sim.extrinsics.rotation.inverse_transform_vector(&(p_imu - sim.extrinsics.translation));
                assert!((p.position - p_radar).norm() < 1e-9);
            }
            // Doppler: exactly -u . v_R for the measured (noise-free) direction.
            let u = p.position.normalize();
            let expect_doppler = wrap_doppler(-u.dot(&truth.radar_velocity), 1.5);
            assert!((p.doppler - expect_doppler).abs() < 1e-12, "doppler {} vs {}", p.doppler, expect_doppler);
            checked += 1;
        }
    }
    assert!(checked > 1000, "only {checked} points checked");
}

#[test]
fn radar_velocity_follows_from_the_imu_kinematics() {
    let sim = short_flight(5, noise_free());
    let (r_ir, t_ir) = (sim.extrinsics.rotation, sim.extrinsics.translation);
    for truth in sim.scan_truth.iter().step_by(7) {
        // v_R as the derivative of the radar origin's world position, in the radar frame.
        let s = truth.t.seconds_since(sim.start);
        let h = 1e-5;
        use sensors::Trajectory;
        let (a, b, k) =
            (sim.trajectory.kinematics(s - h), sim.trajectory.kinematics(s + h), sim.trajectory.kinematics(s));
        let origin = |k: &sensors::trajectory::Kinematics| k.p + k.q * t_ir;
        let v_w = (origin(&b) - origin(&a)) / (2.0 * h);
        let v_r = (k.q * r_ir).inverse_transform_vector(&v_w);
        assert!((v_r - truth.radar_velocity).norm() < 1e-7, "{v_r} vs {}", truth.radar_velocity);
    }
}

#[test]
fn fov_range_clutter_and_cap_are_respected() {
    let cfg = RadarConfig::default();
    let sim = short_flight(7, noise_free());
    let (half_az, half_el) = ((cfg.fov_azimuth_deg / 2.0).to_radians(), (cfg.fov_elevation_deg / 2.0).to_radians());
    for (scan, truth) in sim.scans.iter().zip(&sim.scan_truth) {
        assert!(scan.points.len() <= cfg.max_points);
        for p in &scan.points {
            let r = p.position.norm();
            assert!(r >= cfg.range_min_m - 1e-9 && r <= cfg.range_max_m + 1e-9, "range {r}");
            assert!(p.position.y.atan2(p.position.x).abs() <= half_az + 1e-9);
            assert!((p.position.z / r).asin().abs() <= half_el + 1e-9);
            assert!((-1.5..1.5).contains(&p.doppler));
        }
        assert_eq!(truth.points.len(), scan.points.len());
    }
    let share = sim.stats.clutter_share();
    assert!((0.10..0.20).contains(&share), "clutter share {share}");
    assert!(sim.stats.points_per_scan_median >= 10, "median points {}", sim.stats.points_per_scan_median);
}

#[test]
fn cap_keeps_the_strongest_and_clutter_can_be_off() {
    let sim = short_flight(8, RadarConfig { max_points: 12, clutter_fraction: 0.0, ..noise_free() });
    assert!(sim.scans.iter().all(|s| s.points.len() <= 12));
    assert!(sim.scans.iter().any(|s| s.points.len() == 12));
    assert_eq!(sim.stats.clutter_points, 0);
    for (scan, truth) in sim.scans.iter().zip(&sim.scan_truth) {
        if truth.detected > 12 {
            assert_eq!(scan.points.len(), 12);
        }
    }
}

#[test]
fn doppler_aliases_into_the_unambiguous_interval() {
    let v = 0.1;
    let sim = short_flight(9, RadarConfig { max_unambiguous_velocity_m_s: v, clutter_fraction: 0.0, ..noise_free() });
    let mut wrapped = 0;
    for (scan, truth) in sim.scans.iter().zip(&sim.scan_truth) {
        for (p, t) in scan.points.iter().zip(&truth.points) {
            assert!((-v..v).contains(&p.doppler), "{} outside [-{v}, {v})", p.doppler);
            assert!((p.doppler - wrap_doppler(t.doppler, v)).abs() < 1e-12);
            // The measured value differs from the truth by whole multiples of 2 v.
            let k = (t.doppler - p.doppler) / (2.0 * v);
            assert!((k - k.round()).abs() < 1e-9);
            wrapped += usize::from(k.round() != 0.0);
        }
    }
    assert!(wrapped > 100, "only {wrapped} points aliased");
}

#[test]
fn scans_drop_at_the_requested_rate_without_changing_the_others() {
    let all = short_flight(10, RadarConfig::default());
    let some = short_flight(10, RadarConfig { drop_probability: 0.3, ..RadarConfig::default() });
    let share = some.stats.scans_dropped as f64 / some.stats.scans_generated as f64;
    assert!((0.18..0.42).contains(&share), "dropped share {share}");
    // Every kept scan is identical to the same scan of the run without drops.
    for scan in &some.scans {
        let same = all.scans.iter().find(|s| s.t == scan.t).expect("scan exists without drops");
        assert_eq!(same, scan);
    }
}

#[test]
fn noise_is_near_its_configured_size() {
    let clean = short_flight(11, noise_free());
    let noisy = short_flight(11, RadarConfig::default());
    let (mut range_err, mut doppler_err, mut n) = (0.0, 0.0, 0.0);
    for (scan, truth) in noisy.scans.iter().zip(&noisy.scan_truth) {
        for (p, t) in scan.points.iter().zip(&truth.points) {
            if t.is_clutter() || t.doppler.abs() > 1.3 {
                continue;
            }
            range_err += (p.position.norm() - t.position.norm()).powi(2);
            doppler_err += (p.doppler - t.doppler).powi(2);
            n += 1.0;
        }
    }
    let (rs, ds) = ((range_err / n).sqrt(), (doppler_err / n).sqrt());
    assert!((0.035..0.045).contains(&rs), "range sigma {rs}");
    assert!((0.035..0.045).contains(&ds), "doppler sigma {ds}");
    // Noise does not change which scatterers are detected.
    assert_eq!(clean.scans.len(), noisy.scans.len());
    for (a, b) in clean.scan_truth.iter().zip(&noisy.scan_truth) {
        let ids = |s: &rio_sim::ScanTruth| {
            let mut v: Vec<_> = s.points.iter().filter_map(|p| p.scatterer).collect();
            v.sort_unstable();
            v
        };
        assert_eq!(a.detected, b.detected);
        if a.detected <= 100 {
            assert_eq!(ids(a), ids(b));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn wrap_is_in_range_and_a_whole_number_of_spans_away(d in -20.0..20.0f64, v in 0.05..5.0f64) {
        let w = wrap_doppler(d, v);
        prop_assert!((-v..v).contains(&w));
        let k = (d - w) / (2.0 * v);
        prop_assert!((k - k.round()).abs() < 1e-9);
        if (-v..v).contains(&d) {
            prop_assert_eq!(w, d);
        }
    }
}

#[test]
fn extrinsics_default_to_the_paper_mounting() {
    let sim = short_flight(1, noise_free());
    let boresight = sim.extrinsics.rotation * Vector3::x();
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!((boresight - Vector3::new(s, 0.0, -s)).norm() < 1e-12, "forward and 45 deg down");
    assert_eq!(sim.extrinsics.translation, Vector3::new(0.075, -0.01, -0.04));
}
