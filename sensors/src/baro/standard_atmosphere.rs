//! The standard atmosphere's pressure-height relation (the troposphere of the 1976 US
//! Standard Atmosphere, as barometer datasheets such as the BMP388's and MS5611's give it):
//! h = 44330 m * (1 - (p / p_ref)^(1/5.255)), with p_ref the pressure at h = 0.

/// Standard sea-level pressure, Pa.
pub const SEA_LEVEL_PA: f64 = 101_325.0;
/// The height scale of the relation, m (T0 / L of the standard troposphere).
pub const ALTITUDE_SCALE_M: f64 = 44_330.0;
/// The exponent of the relation, g M / (R L).
pub const EXPONENT: f64 = 5.255;

/// Height above the level where the pressure is `reference_pa`, m, for a pressure `pressure_pa`.
/// Both must be positive; the result is NaN otherwise.
pub fn height_m(pressure_pa: f64, reference_pa: f64) -> f64 {
    ALTITUDE_SCALE_M * (1.0 - (pressure_pa / reference_pa).powf(1.0 / EXPONENT))
}

/// dh/dp of [`height_m`] at `pressure_pa`, m/Pa (negative: the pressure falls with height;
/// about -0.083 m/Pa near sea level, i.e. 1 hPa per 8.3 m). The Jacobian of a height
/// measurement model with respect to the pressure.
pub fn height_per_pa(pressure_pa: f64, reference_pa: f64) -> f64 {
    let ratio = pressure_pa / reference_pa;
    -ALTITUDE_SCALE_M / (EXPONENT * reference_pa) * ratio.powf(1.0 / EXPONENT - 1.0)
}

/// The inverse of [`height_m`]: the pressure at `height_m` above the level of `reference_pa`, Pa.
pub fn pressure_pa(height_m: f64, reference_pa: f64) -> f64 {
    reference_pa * (1.0 - height_m / ALTITUDE_SCALE_M).powf(EXPONENT)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_pressure_is_height_zero() {
        assert_eq!(height_m(SEA_LEVEL_PA, SEA_LEVEL_PA), 0.0);
        assert_eq!(height_m(95_000.0, 95_000.0), 0.0);
    }

    #[test]
    fn one_hectopascal_is_about_eight_metres_near_sea_level() {
        let h = height_m(SEA_LEVEL_PA - 100.0, SEA_LEVEL_PA);
        assert!((8.2..8.5).contains(&h), "1 hPa below sea-level pressure is {h} m up");
        // Pressure falls with height, and more slowly higher up.
        assert!(height_m(SEA_LEVEL_PA + 100.0, SEA_LEVEL_PA) < 0.0);
        let h_high = height_m(80_000.0 - 100.0, SEA_LEVEL_PA) - height_m(80_000.0, SEA_LEVEL_PA);
        assert!(h_high > h);
    }

    #[test]
    fn a_textbook_height() {
        // 89875 Pa is about 1000 m in the standard atmosphere.
        let h = height_m(89_875.0, SEA_LEVEL_PA);
        assert!((h - 1000.0).abs() < 2.0, "{h}");
    }

    #[test]
    fn the_derivative_matches_a_finite_difference() {
        for &(p, p_ref) in &[(SEA_LEVEL_PA, SEA_LEVEL_PA), (100_000.0, 101_000.0), (70_000.0, SEA_LEVEL_PA)] {
            let dp = 0.5;
            let fd = (height_m(p + dp, p_ref) - height_m(p - dp, p_ref)) / (2.0 * dp);
            let d = height_per_pa(p, p_ref);
            assert!((d - fd).abs() < 1e-9 * d.abs().max(1.0), "at {p} Pa: {d} vs {fd}");
        }
        assert!((height_per_pa(SEA_LEVEL_PA, SEA_LEVEL_PA) + 0.0833).abs() < 1e-3);
    }

    #[test]
    fn pressure_is_the_inverse_of_height() {
        for &h in &[-50.0, 0.0, 3.7, 120.0, 2500.0] {
            let p = pressure_pa(h, SEA_LEVEL_PA);
            assert!((height_m(p, SEA_LEVEL_PA) - h).abs() < 1e-9, "{h} m");
        }
    }
}
