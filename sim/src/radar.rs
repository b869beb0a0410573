//! An FMCW radar like a TI AWR1843 indoors: detections of the world's scatterers
//! inside the field of view, with a detection probability from a simple link
//! budget, measurement noise in range, azimuth, elevation and Doppler, Doppler
//! aliasing, clutter (ghost) points and the driver's cap on points per scan.

use super::error::{Section, SimConfigError};
use super::rng::SimRng;
use super::world::{Scatterer, World};
use nalgebra::{Isometry3, Vector3};
use sensors::{RadarPoint, RadarScan, Time};
use serde::{Deserialize, Serialize};

/// The radar model's settings. Angles in degrees, as datasheets give them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RadarConfig {
    /// Scan rate, Hz.
    pub rate_hz: f64,
    /// Full azimuth field of view (about radar z), deg: +-half on either side of boresight.
    pub fov_azimuth_deg: f64,
    /// Full elevation field of view, deg.
    pub fov_elevation_deg: f64,
    /// Nearest detectable range, m.
    pub range_min_m: f64,
    /// Farthest detectable range, m.
    pub range_max_m: f64,
    /// Range noise (1 sigma), m.
    pub range_sigma_m: f64,
    /// Azimuth noise (1 sigma), deg.
    pub azimuth_sigma_deg: f64,
    /// Elevation noise (1 sigma), deg: larger than azimuth, the AWR1843 has few elevation antennas.
    pub elevation_sigma_deg: f64,
    /// Doppler noise (1 sigma), m/s.
    pub doppler_sigma_m_s: f64,
    /// Reported intensity noise (1 sigma), dB.
    pub intensity_sigma_db: f64,
    /// Unambiguous radial speed, m/s: Doppler wraps into [-v, v).
    pub max_unambiguous_velocity_m_s: f64,
    /// Expected share of clutter (ghost) points among the detections, before the cap; in [0, 1).
    pub clutter_fraction: f64,
    /// Clutter Doppler is uniform in +-this before wrapping, m/s.
    pub clutter_doppler_max_m_s: f64,
    /// At most this many points per scan: the strongest (highest SNR) are kept, as a
    /// CFAR peak list truncated by the driver.
    pub max_points: usize,
    /// Probability that a whole scan is lost (e.g. a USB frame drop), in [0, 1].
    pub drop_probability: f64,
    /// SNR of a reflectivity-1 scatterer at 1 m on boresight, dB.
    pub snr_at_1m_db: f64,
    /// Fall of SNR with range, dB per decade (40 for a point target, 20 for a beam-filling surface).
    pub range_loss_db_per_decade: f64,
    /// SNR loss at the azimuth edge of the field of view, dB (quadratic in between).
    pub azimuth_edge_loss_db: f64,
    /// SNR loss at the elevation edge of the field of view, dB.
    pub elevation_edge_loss_db: f64,
    /// Surfaces return cos(incidence)^p of their power: the SNR changes by 10 p log10 cos.
    pub incidence_power: f64,
    /// SNR at which detection is 50 % likely, dB.
    pub detection_threshold_db: f64,
    /// Softness of the detection threshold (logistic scale), dB.
    pub detection_softness_db: f64,
    /// Detection probability far above the threshold, in [0, 1].
    pub max_detection_probability: f64,
    /// No measurement noise (range, angles, Doppler, intensity); detection, clutter and
    /// drops stay random, and a noisy and a noise-free run of one seed share them.
    pub noise_free: bool,
    /// Where the radar sits on the IMU.
    pub mounting: Mounting,
    /// How far the radar's stamps lag its measurements on the IMU's clock, s: a scan
    /// measured at `t` is stamped `t − time_offset_s` (a radar on a clock of its own, or a
    /// latency nobody took off). The estimator's `[time_offset]` estimates it
    /// (docs/rio-models.md, "Radar time offset"). Default 0; |offset| < 1 s.
    pub time_offset_s: f64,
}

/// The radar's pose in the IMU frame: p_I = R_IR p_R + translation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Mounting {
    /// Radar origin in the IMU frame, m.
    pub translation_m: [f64; 3],
    /// R_IR as a Hamilton quaternion x, y, z, w (normalised on use).
    pub rotation_xyzw: [f64; 4],
}

impl Default for Mounting {
    /// As in the paper: in front of the IMU, tilted 45 deg down (about +y).
    fn default() -> Self {
        let (s, c) = (std::f64::consts::PI / 8.0).sin_cos();
        Mounting { translation_m: [0.075, -0.01, -0.04], rotation_xyzw: [0.0, s, 0.0, c] }
    }
}

impl Default for RadarConfig {
    fn default() -> Self {
        RadarConfig {
            rate_hz: 15.0,
            fov_azimuth_deg: 120.0,
            fov_elevation_deg: 30.0,
            range_min_m: 0.3,
            range_max_m: 10.0,
            range_sigma_m: 0.04,
            azimuth_sigma_deg: 1.5,
            elevation_sigma_deg: 3.0,
            doppler_sigma_m_s: 0.04,
            intensity_sigma_db: 1.5,
            max_unambiguous_velocity_m_s: 1.5,
            clutter_fraction: 0.15,
            clutter_doppler_max_m_s: 2.0,
            max_points: 100,
            drop_probability: 0.0,
            snr_at_1m_db: 38.0,
            range_loss_db_per_decade: 30.0,
            azimuth_edge_loss_db: 3.0,
            elevation_edge_loss_db: 3.0,
            incidence_power: 2.0,
            detection_threshold_db: 12.0,
            detection_softness_db: 2.0,
            max_detection_probability: 0.9,
            noise_free: false,
            mounting: Mounting::default(),
            time_offset_s: 0.0,
        }
    }
}

impl RadarConfig {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimConfigError> {
        let s = Section("radar");
        let pos = |name, x: f64| s.check(x.is_finite() && x > 0.0, name, "positive", x);
        let non_neg = |name, x: f64| s.check(x.is_finite() && x >= 0.0, name, "non-negative", x);
        let unit = |name, x: f64| s.check((0.0..=1.0).contains(&x), name, "in [0, 1]", x);
        pos("rate_hz", self.rate_hz)?;
        let fov = |x: f64| x > 0.0 && x < 180.0;
        s.check(fov(self.fov_azimuth_deg), "fov_azimuth_deg", "in (0, 180)", self.fov_azimuth_deg)?;
        s.check(fov(self.fov_elevation_deg), "fov_elevation_deg", "in (0, 180)", self.fov_elevation_deg)?;
        non_neg("range_min_m", self.range_min_m)?;
        let max = self.range_max_m;
        s.check(max.is_finite() && max > self.range_min_m, "range_max_m", "above range_min_m", max)?;
        non_neg("range_sigma_m", self.range_sigma_m)?;
        non_neg("azimuth_sigma_deg", self.azimuth_sigma_deg)?;
        non_neg("elevation_sigma_deg", self.elevation_sigma_deg)?;
        non_neg("doppler_sigma_m_s", self.doppler_sigma_m_s)?;
        non_neg("intensity_sigma_db", self.intensity_sigma_db)?;
        pos("max_unambiguous_velocity_m_s", self.max_unambiguous_velocity_m_s)?;
        s.check((0.0..1.0).contains(&self.clutter_fraction), "clutter_fraction", "in [0, 1)", self.clutter_fraction)?;
        non_neg("clutter_doppler_max_m_s", self.clutter_doppler_max_m_s)?;
        unit("drop_probability", self.drop_probability)?;
        unit("max_detection_probability", self.max_detection_probability)?;
        let offset = self.time_offset_s;
        s.check(offset.is_finite() && offset.abs() < 1.0, "time_offset_s", "within (-1, 1) s", offset)?;
        for (name, x) in [("snr_at_1m_db", self.snr_at_1m_db), ("detection_threshold_db", self.detection_threshold_db)]
        {
            s.check(x.is_finite(), name, "finite", x)?;
        }
        non_neg("range_loss_db_per_decade", self.range_loss_db_per_decade)?;
        non_neg("azimuth_edge_loss_db", self.azimuth_edge_loss_db)?;
        non_neg("elevation_edge_loss_db", self.elevation_edge_loss_db)?;
        non_neg("incidence_power", self.incidence_power)?;
        pos("detection_softness_db", self.detection_softness_db)?;
        let m = &self.mounting;
        if let Some(x) = m.translation_m.iter().find(|x| !x.is_finite()) {
            return s.check(false, "mounting.translation_m", "finite", *x);
        }
        let qn = m.rotation_xyzw.iter().map(|x| x * x).sum::<f64>().sqrt();
        s.check(qn.is_finite() && qn > 1e-6, "mounting.rotation_xyzw", "of non-zero norm", qn)
    }
}

/// Wraps a radial speed into [-v, v), as an FMCW radar's Doppler FFT does.
pub fn wrap_doppler(doppler: f64, v_max: f64) -> f64 {
    let span = 2.0 * v_max;
    let wrapped = doppler - span * ((doppler + v_max) / span).floor();
    // Rounding can land exactly on +v; that bin is -v.
    if wrapped >= v_max {
        wrapped - span
    } else {
        wrapped
    }
}

/// What produced one detection, and its noise-free values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointTruth {
    /// The scatterer's id, or `None` for a clutter point.
    pub scatterer: Option<u32>,
    /// Noise-free position, radar frame, m (for clutter: where it was placed).
    pub position: Vector3<f64>,
    /// Noise-free radial speed before aliasing, m/s (for clutter: the drawn value).
    pub doppler: f64,
}

impl PointTruth {
    pub fn is_clutter(&self) -> bool {
        self.scatterer.is_none()
    }
}

/// One measured scan and the truth behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanWithTruth {
    pub scan: RadarScan,
    /// One per point of `scan`, in the same order.
    pub points: Vec<PointTruth>,
    /// Scatterers inside the field of view and range limits (and facing the radar).
    pub visible: usize,
    /// Detections (real plus clutter) before the cap on points.
    pub detected: usize,
}

/// A detection before it is sorted and capped.
struct Candidate {
    point: RadarPoint,
    truth: PointTruth,
    /// Measured SNR, dB: the cap keeps the strongest.
    snr_db: f64,
}

/// The radar model with its derived constants.
#[derive(Clone, Debug)]
pub struct RadarModel {
    cfg: RadarConfig,
    half_az: f64,
    half_el: f64,
    sin_half_el: f64,
    /// cos of the half-angle of the cone around boresight that holds the whole field of view.
    cos_cone: f64,
}

impl RadarModel {
    /// `cfg` must have passed [`RadarConfig::validate`].
    pub fn new(cfg: &RadarConfig) -> Self {
        let half_az = cfg.fov_azimuth_deg.to_radians() / 2.0;
        let half_el = cfg.fov_elevation_deg.to_radians() / 2.0;
        // The farthest FoV corner from boresight: cos = cos(az) cos(el).
        let cos_cone = (half_az.cos() * half_el.cos()).min(half_az.cos().min(half_el.cos()));
        RadarModel { cfg: cfg.clone(), half_az, half_el, sin_half_el: half_el.sin(), cos_cone }
    }

    pub fn config(&self) -> &RadarConfig {
        &self.cfg
    }

    /// Whether a radar-frame position is inside the field of view and range limits.
    pub fn in_view(&self, p: &Vector3<f64>) -> bool {
        let r = p.norm();
        if !(r >= self.cfg.range_min_m && r <= self.cfg.range_max_m) || p.x <= 0.0 {
            return false;
        }
        p.y.atan2(p.x).abs() <= self.half_az && (p.z / r).abs() <= self.sin_half_el
    }

    /// One scan at time `t`, with the radar at `world_from_radar` moving at `v_radar`
    /// (radar frame, m/s).
    pub fn scan(
        &self,
        t: Time,
        world: &World,
        world_from_radar: &Isometry3<f64>,
        v_radar: &Vector3<f64>,
        rng: &mut SimRng,
    ) -> ScanWithTruth {
        let cfg = &self.cfg;
        let boresight_w = world_from_radar.rotation * Vector3::x();
        let origin_w = world_from_radar.translation.vector;
        let mut found = Vec::new();
        let mut visible = 0;
        for s in &world.scatterers {
            let d_w = s.position - origin_w;
            let r2 = d_w.norm_squared();
            // Cheap cone-and-range cull in the world frame before any trigonometry.
            if r2 > cfg.range_max_m * cfg.range_max_m || r2 < cfg.range_min_m * cfg.range_min_m {
                continue;
            }
            let along = d_w.dot(&boresight_w);
            if along <= 0.0 || along * along < self.cos_cone * self.cos_cone * r2 {
                continue;
            }
            let p = world_from_radar.inverse_transform_vector(&d_w);
            if !self.in_view(&p) {
                continue;
            }
            let Some(snr) = self.true_snr(s, &p, &d_w) else { continue };
            visible += 1;
            let detect = cfg.max_detection_probability
                / (1.0 + (-(snr - cfg.detection_threshold_db) / cfg.detection_softness_db).exp());
            if !rng.chance(detect) {
                continue;
            }
            found.push(self.measure(s, &p, snr, v_radar, rng));
        }
        let real = found.len();
        let ghosts = rng.round_stochastic(real as f64 * cfg.clutter_fraction / (1.0 - cfg.clutter_fraction));
        for _ in 0..ghosts {
            found.push(self.clutter(rng));
        }
        let detected = found.len();
        // The strongest first for the cap; then by range, as the radar lists its peaks.
        found.sort_by(|a, b| b.snr_db.total_cmp(&a.snr_db));
        found.truncate(cfg.max_points);
        found.sort_by(|a, b| a.point.position.norm_squared().total_cmp(&b.point.position.norm_squared()));
        let points = found.iter().map(|c| c.truth).collect();
        let scan = RadarScan { t, points: found.into_iter().map(|c| c.point).collect() };
        ScanWithTruth { scan, points, visible, detected }
    }

    /// The link budget; `None` when the scatterer's surface faces away from the radar.
    fn true_snr(&self, s: &Scatterer, p: &Vector3<f64>, d_w: &Vector3<f64>) -> Option<f64> {
        let cfg = &self.cfg;
        let r = p.norm();
        let incidence_db = match s.normal {
            Some(n) => {
                let cos_i = -n.dot(d_w) / r;
                if cos_i <= 1e-3 {
                    return None;
                }
                10.0 * cfg.incidence_power * cos_i.log10()
            }
            None => 0.0,
        };
        if s.reflectivity <= 0.0 {
            return None;
        }
        let az = p.y.atan2(p.x) / self.half_az;
        let el = (p.z / r).asin() / self.half_el;
        Some(
            cfg.snr_at_1m_db + 10.0 * s.reflectivity.log10()
                - cfg.range_loss_db_per_decade * r.log10()
                - cfg.azimuth_edge_loss_db * az * az
                - cfg.elevation_edge_loss_db * el * el
                + incidence_db,
        )
    }

    /// Noise in the radar's own coordinates (range, azimuth, elevation), then back to xyz.
    /// Noise is always drawn (and scaled to zero when noise-free) so that both runs share
    /// every later draw.
    fn measure(
        &self,
        s: &Scatterer,
        p: &Vector3<f64>,
        snr: f64,
        v_radar: &Vector3<f64>,
        rng: &mut SimRng,
    ) -> Candidate {
        let cfg = &self.cfg;
        let k = if cfg.noise_free { 0.0 } else { 1.0 };
        let r = p.norm();
        let doppler = -p.dot(v_radar) / r;
        let (dr, daz, del, dd, di) = (rng.normal(), rng.normal(), rng.normal(), rng.normal(), rng.normal());
        let position = if cfg.noise_free {
            *p
        } else {
            let rm = (r + k * cfg.range_sigma_m * dr).max(0.0);
            let az = p.y.atan2(p.x) + k * cfg.azimuth_sigma_deg.to_radians() * daz;
            let el = (p.z / r).asin() + k * cfg.elevation_sigma_deg.to_radians() * del;
            spherical_to_xyz(rm, az, el)
        };
        let measured_snr = snr + k * cfg.intensity_sigma_db * di;
        Candidate {
            point: RadarPoint {
                position,
                doppler: wrap_doppler(doppler + k * cfg.doppler_sigma_m_s * dd, cfg.max_unambiguous_velocity_m_s),
                intensity: Some(measured_snr),
            },
            truth: PointTruth { scatterer: Some(s.id), position: *p, doppler },
            snr_db: measured_snr,
        }
    }

    /// A ghost: anywhere in the field of view and range, any Doppler, weak.
    fn clutter(&self, rng: &mut SimRng) -> Candidate {
        let cfg = &self.cfg;
        let r = rng.uniform_in(cfg.range_min_m, cfg.range_max_m);
        let az = rng.uniform_in(-self.half_az, self.half_az);
        // Uniform in sin(el) spreads points evenly over the solid angle.
        let el = rng.uniform_in(-self.sin_half_el, self.sin_half_el).asin();
        let doppler = rng.uniform_in(-cfg.clutter_doppler_max_m_s, cfg.clutter_doppler_max_m_s);
        let snr = cfg.detection_threshold_db + rng.uniform_in(-3.0, 6.0);
        let position = spherical_to_xyz(r, az, el);
        Candidate {
            point: RadarPoint {
                position,
                doppler: wrap_doppler(doppler, cfg.max_unambiguous_velocity_m_s),
                intensity: Some(snr),
            },
            truth: PointTruth { scatterer: None, position, doppler },
            snr_db: snr,
        }
    }
}

/// Radar-frame point from range, azimuth (about z, from x towards y) and elevation (towards z).
pub fn spherical_to_xyz(range: f64, azimuth: f64, elevation: f64) -> Vector3<f64> {
    let (sa, ca) = azimuth.sin_cos();
    let (se, ce) = elevation.sin_cos();
    Vector3::new(range * ce * ca, range * ce * sa, range * se)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_lands_in_the_half_open_interval() {
        for &(d, v, expect) in &[
            (0.3, 1.5, 0.3),
            (1.6, 1.5, -1.4),
            (-1.6, 1.5, 1.4),
            (1.5, 1.5, -1.5),
            (-1.5, 1.5, -1.5),
            (4.6, 1.5, -1.4),
        ] {
            let w = wrap_doppler(d, v);
            assert!((w - expect).abs() < 1e-12, "wrap({d}, {v}) = {w}, expected {expect}");
            assert!((-v..v).contains(&w));
        }
    }

    #[test]
    fn spherical_round_trip_and_fov() {
        let model = RadarModel::new(&RadarConfig::default());
        let p = spherical_to_xyz(3.0, 0.5, -0.2);
        assert!((p.norm() - 3.0).abs() < 1e-12 && (p.y.atan2(p.x) - 0.5).abs() < 1e-12);
        assert!(model.in_view(&p));
        assert!(!model.in_view(&spherical_to_xyz(3.0, 1.1, 0.0)), "beyond 60 deg azimuth");
        assert!(!model.in_view(&spherical_to_xyz(3.0, 0.0, 0.3)), "beyond 15 deg elevation");
        assert!(!model.in_view(&spherical_to_xyz(0.2, 0.0, 0.0)) && !model.in_view(&spherical_to_xyz(10.5, 0.0, 0.0)));
    }

    #[test]
    fn bad_config_is_an_error() {
        assert!(RadarConfig::default().validate().is_ok());
        assert!(RadarConfig { clutter_fraction: 1.0, ..Default::default() }.validate().is_err());
        assert!(RadarConfig { range_max_m: 0.1, ..Default::default() }.validate().is_err());
        assert!(RadarConfig { rate_hz: f64::NAN, ..Default::default() }.validate().is_err());
        let mounting = Mounting { rotation_xyzw: [0.0; 4], ..Default::default() };
        assert!(RadarConfig { mounting, ..Default::default() }.validate().is_err());
    }
}
