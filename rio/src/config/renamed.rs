//! Keys renamed since the previous release. A file that uses an old name still loads, with
//! a warning naming the new key; a file that sets both names is an error naming both.

use std::fmt;

/// An old key of a configuration file, moved to its new name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenamedKey {
    /// `section.key` as the file wrote it.
    pub old: &'static str,
    /// `section.key` it now is.
    pub new: &'static str,
}

impl fmt::Display for RenamedKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` is now `{}` (the old name is read for this release only)", self.old, self.new)
    }
}

/// `(old, new)`: matching settings sit under `association` (they drive landmarks as well as
/// trails), the Doppler reset is not a gate, and every setting with a unit names it.
const RENAMED: &[(&str, &str)] = &[
    ("trails.gate_probability", "association.gate_probability"),
    ("trails.prediction_sigma", "association.prediction_sigma_m"),
    ("trails.ambiguity_margin", "association.ambiguity_margin"),
    ("trails.merge_within", "association.merge_within"),
    ("gating.doppler_reset_after", "updates.doppler_reset_after_scans"),
    ("radar.range_sigma", "radar.range_sigma_m"),
    ("radar.doppler_sigma", "radar.doppler_sigma_m_s"),
    ("calibration.translation_sigma", "calibration.translation_sigma_m"),
    ("preprocess.min_range", "preprocess.min_range_m"),
    ("preprocess.max_range", "preprocess.max_range_m"),
    ("doppler_unwrap.unambiguous_velocity", "doppler_unwrap.unambiguous_velocity_m_s"),
    ("doppler_unwrap.boundary_margin", "doppler_unwrap.boundary_margin_m_s"),
    ("ransac.inlier_threshold", "ransac.inlier_threshold_m_s"),
    ("ransac.doppler_sigma", "ransac.doppler_sigma_m_s"),
    ("zero_velocity.resolution", "zero_velocity.doppler_floor_m_s"),
    ("zero_velocity.sigma", "zero_velocity.sigma_m_s"),
    ("zero_velocity.accel_shift_floor", "zero_velocity.accel_shift_floor_m_s2"),
    ("zero_velocity.gyro_shift_floor", "zero_velocity.gyro_shift_floor_rad_s"),
    ("barometer.offset_drift", "barometer.offset_drift_m_per_sqrt_s"),
];

/// Both the old and the new name of a key are set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{}` and its new name `{}` are both set: keep `{}`", .0.old, .0.new, .0.new)]
pub struct BothNamesSet(pub RenamedKey);

/// Moves every old key of `table` to its new name, returning what it moved.
pub(super) fn migrate(table: &mut toml::Table) -> Result<Vec<RenamedKey>, BothNamesSet> {
    let mut moved = Vec::new();
    for &(old, new) in RENAMED {
        let key = RenamedKey { old, new };
        let (old_section, old_name) = old.split_once('.').expect("section.key");
        let Some(value) = table.get_mut(old_section).and_then(|s| s.as_table_mut()).and_then(|s| s.remove(old_name))
        else {
            continue;
        };
        let (new_section, new_name) = new.split_once('.').expect("section.key");
        let section = table.entry(new_section).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let Some(section) = section.as_table_mut() else { continue };
        if section.contains_key(new_name) {
            return Err(BothNamesSet(key));
        }
        section.insert(new_name.to_string(), value);
        moved.push(key);
    }
    Ok(moved)
}
