//! The static world the radar sees: a room's floor, walls and ceiling sampled as
//! surface points, plus a few strong objects (corner reflectors and boxes).
//! Everything is drawn from the seed, so a seed gives the same room every time.

use super::error::{Section, SimConfigError};
use super::rng::SimRng;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// What a scatterer belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScattererKind {
    Floor,
    Wall,
    Ceiling,
    /// A trihedral corner reflector on a stand: bright from every direction.
    CornerReflector,
    /// A face point of a box standing on the floor.
    BoxFace,
}

/// One static point reflector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scatterer {
    /// Index in [`World::scatterers`].
    pub id: u32,
    pub kind: ScattererKind,
    /// World frame, m.
    pub position: Vector3<f64>,
    /// Outward unit normal of the surface it lies on (into the room); `None` for
    /// reflectors that return energy in every direction.
    pub normal: Option<Vector3<f64>>,
    /// Linear radar cross-section relative to a bright surface patch (1.0 = 0 dB).
    pub reflectivity: f64,
}

/// The room and its contents.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// The room's lowest corner in the world frame, m. The flight starts at the world
    /// origin, e.g. on a table 0.8 m above the floor.
    pub room_min_m: [f64; 3],
    /// Room extent along world x, y, z, m.
    pub room_size_m: [f64; 3],
    /// Surface points per square metre of floor, 1/m^2.
    pub floor_density_per_m2: f64,
    /// Surface points per square metre of wall, 1/m^2.
    pub wall_density_per_m2: f64,
    /// Surface points per square metre of ceiling, 1/m^2.
    pub ceiling_density_per_m2: f64,
    /// Reflectivity range of surface points (uniform), linear.
    pub surface_reflectivity: [f64; 2],
    /// Number of corner reflectors on stands.
    pub corner_reflectors: usize,
    /// Reflectivity of a corner reflector, linear (10 = +10 dB over a bright patch).
    pub corner_reflectivity: f64,
    /// Height range of the reflectors above the floor, m.
    pub corner_height_m: [f64; 2],
    /// Number of boxes on the floor.
    pub boxes: usize,
    /// Edge length range of a (cubic) box, m.
    pub box_size_m: [f64; 2],
    /// Points per square metre of box face, 1/m^2.
    pub box_density_per_m2: f64,
    /// Reflectivity range of box faces (uniform), linear.
    pub box_reflectivity: [f64; 2],
    /// Objects keep at least this distance from the walls and from the start point, m.
    pub object_clearance_m: f64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            room_min_m: [-4.0, -3.0, -0.8],
            room_size_m: [10.0, 8.0, 4.0],
            floor_density_per_m2: 5.0,
            wall_density_per_m2: 2.0,
            ceiling_density_per_m2: 1.0,
            surface_reflectivity: [0.1, 0.7],
            corner_reflectors: 6,
            corner_reflectivity: 10.0,
            corner_height_m: [0.3, 1.5],
            boxes: 4,
            box_size_m: [0.3, 0.8],
            box_density_per_m2: 12.0,
            box_reflectivity: [0.8, 1.0],
            object_clearance_m: 0.8,
        }
    }
}

impl WorldConfig {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimConfigError> {
        let s = Section("world");
        for x in self.room_min_m {
            s.check(x.is_finite(), "room_min_m", "finite", x)?;
        }
        for x in self.room_size_m {
            s.check(x.is_finite() && x > 0.0, "room_size_m", "positive", x)?;
        }
        for (name, d) in [
            ("floor_density_per_m2", self.floor_density_per_m2),
            ("wall_density_per_m2", self.wall_density_per_m2),
            ("ceiling_density_per_m2", self.ceiling_density_per_m2),
            ("box_density_per_m2", self.box_density_per_m2),
        ] {
            s.check(d.is_finite() && (0.0..=1000.0).contains(&d), name, "in [0, 1000] points per m^2", d)?;
        }
        for (name, r) in [
            ("surface_reflectivity", self.surface_reflectivity),
            ("corner_height_m", self.corner_height_m),
            ("box_size_m", self.box_size_m),
            ("box_reflectivity", self.box_reflectivity),
        ] {
            let ok = r.iter().all(|x| x.is_finite()) && r[0] >= 0.0 && r[0] <= r[1];
            s.check_interval(ok, name, "a range [low, high] with 0 <= low <= high", r)?;
        }
        let c = self.corner_reflectivity;
        s.check(c.is_finite() && c >= 0.0, "corner_reflectivity", "non-negative", c)?;
        for (name, n) in [("corner_reflectors", self.corner_reflectors), ("boxes", self.boxes)] {
            s.check(n <= 10_000, name, "at most 10000", n as f64)?;
        }
        let room = self.room_size_m;
        let c = self.object_clearance_m;
        s.check(c.is_finite() && c >= 0.0, "object_clearance_m", "non-negative", c)?;
        let footprint = 2.0 * c + self.box_size_m[1];
        s.check_rule(
            room[0] > footprint && room[1] > footprint,
            "the room is too small for objects with this clearance \
             (room_size_m x and y must exceed 2 object_clearance_m + the largest box_size_m)",
        )?;
        s.check_rule(
            self.corner_height_m[1] < room[2] && self.box_size_m[1] < room[2],
            "objects must be lower than the room (corner_height_m and box_size_m below room_size_m z)",
        )
    }
}

/// The scatterers of one room.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    pub scatterers: Vec<Scatterer>,
    /// The room's lowest and highest corners, m.
    pub room_min: Vector3<f64>,
    pub room_max: Vector3<f64>,
}

impl World {
    /// Builds the room from `cfg` (validated by the caller) and `seed`.
    pub fn generate(cfg: &WorldConfig, seed: u64) -> World {
        let mut rng = SimRng::new(seed);
        let lo = Vector3::from(cfg.room_min_m);
        let hi = lo + Vector3::from(cfg.room_size_m);
        let mut b = Builder { scatterers: Vec::new() };
        let [sx, sy, sz] = cfg.room_size_m;
        let refl = cfg.surface_reflectivity;
        // Each surface as (kind, corner, two edge vectors, inward normal, density).
        let surfaces = [
            (
                ScattererKind::Floor,
                lo,
                Vector3::new(sx, 0.0, 0.0),
                Vector3::new(0.0, sy, 0.0),
                Vector3::z(),
                cfg.floor_density_per_m2,
            ),
            (
                ScattererKind::Ceiling,
                Vector3::new(lo.x, lo.y, hi.z),
                Vector3::new(sx, 0.0, 0.0),
                Vector3::new(0.0, sy, 0.0),
                -Vector3::z(),
                cfg.ceiling_density_per_m2,
            ),
            (
                ScattererKind::Wall,
                lo,
                Vector3::new(sx, 0.0, 0.0),
                Vector3::new(0.0, 0.0, sz),
                Vector3::y(),
                cfg.wall_density_per_m2,
            ),
            (
                ScattererKind::Wall,
                Vector3::new(lo.x, hi.y, lo.z),
                Vector3::new(sx, 0.0, 0.0),
                Vector3::new(0.0, 0.0, sz),
                -Vector3::y(),
                cfg.wall_density_per_m2,
            ),
            (
                ScattererKind::Wall,
                lo,
                Vector3::new(0.0, sy, 0.0),
                Vector3::new(0.0, 0.0, sz),
                Vector3::x(),
                cfg.wall_density_per_m2,
            ),
            (
                ScattererKind::Wall,
                Vector3::new(hi.x, lo.y, lo.z),
                Vector3::new(0.0, sy, 0.0),
                Vector3::new(0.0, 0.0, sz),
                -Vector3::x(),
                cfg.wall_density_per_m2,
            ),
        ];
        for (kind, corner, e1, e2, normal, density) in surfaces {
            b.sample_face(&mut rng, kind, corner, e1, e2, normal, density, refl);
        }
        let c = cfg.object_clearance_m;
        let spot = |rng: &mut SimRng, margin: f64| {
            // Rejection keeps objects off the take-off point (bounded: a room placed so
            // that every spot is near the start keeps the last draw).
            let mut xy = (0.0, 0.0);
            for _ in 0..1000 {
                xy = (
                    rng.uniform_in(lo.x + c + margin, hi.x - c - margin),
                    rng.uniform_in(lo.y + c + margin, hi.y - c - margin),
                );
                if xy.0 * xy.0 + xy.1 * xy.1 > c * c {
                    break;
                }
            }
            xy
        };
        for _ in 0..cfg.corner_reflectors {
            let (x, y) = spot(&mut rng, 0.0);
            let z = lo.z + rng.uniform_in(cfg.corner_height_m[0], cfg.corner_height_m[1]);
            b.push(ScattererKind::CornerReflector, Vector3::new(x, y, z), None, cfg.corner_reflectivity);
        }
        for _ in 0..cfg.boxes {
            let size = rng.uniform_in(cfg.box_size_m[0], cfg.box_size_m[1]);
            let (x, y) = spot(&mut rng, size / 2.0);
            let yaw = rng.uniform_in(0.0, std::f64::consts::FRAC_PI_2);
            b.sample_box(&mut rng, Vector3::new(x, y, lo.z), size, yaw, cfg);
        }
        World { scatterers: b.scatterers, room_min: lo, room_max: hi }
    }
}

struct Builder {
    scatterers: Vec<Scatterer>,
}

impl Builder {
    fn push(&mut self, kind: ScattererKind, position: Vector3<f64>, normal: Option<Vector3<f64>>, reflectivity: f64) {
        let id = self.scatterers.len() as u32;
        self.scatterers.push(Scatterer { id, kind, position, normal, reflectivity });
    }

    /// Uniform points on the parallelogram corner + [0,1] e1 + [0,1] e2; the count is
    /// area x density, so denser rooms need no other setting.
    #[allow(clippy::too_many_arguments)]
    fn sample_face(
        &mut self,
        rng: &mut SimRng,
        kind: ScattererKind,
        corner: Vector3<f64>,
        e1: Vector3<f64>,
        e2: Vector3<f64>,
        normal: Vector3<f64>,
        density: f64,
        reflectivity: [f64; 2],
    ) {
        let count = rng.round_stochastic(e1.cross(&e2).norm() * density);
        for _ in 0..count {
            let p = corner + e1 * rng.uniform_in(0.0, 1.0) + e2 * rng.uniform_in(0.0, 1.0);
            let r = rng.uniform_in(reflectivity[0], reflectivity[1]);
            self.push(kind, p, Some(normal), r);
        }
    }

    /// A cube standing on the floor at `base` (centre of its bottom face), turned by `yaw`:
    /// its four sides and top (the bottom is hidden).
    fn sample_box(&mut self, rng: &mut SimRng, base: Vector3<f64>, size: f64, yaw: f64, cfg: &WorldConfig) {
        let (s, c) = yaw.sin_cos();
        let ex = Vector3::new(c, s, 0.0) * size;
        let ey = Vector3::new(-s, c, 0.0) * size;
        let ez = Vector3::z() * size;
        let origin = base - ex / 2.0 - ey / 2.0;
        let faces = [
            (origin, ex, ez, -ey.normalize()),
            (origin + ey, ex, ez, ey.normalize()),
            (origin, ey, ez, -ex.normalize()),
            (origin + ex, ey, ez, ex.normalize()),
            (origin + ez, ex, ey, Vector3::z()),
        ];
        for (corner, e1, e2, normal) in faces {
            let (kind, d, r) = (ScattererKind::BoxFace, cfg.box_density_per_m2, cfg.box_reflectivity);
            self.sample_face(rng, kind, corner, e1, e2, normal, d, r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_room_and_points_lie_on_their_surfaces() {
        let cfg = WorldConfig::default();
        cfg.validate().unwrap();
        let (a, b) = (World::generate(&cfg, 5), World::generate(&cfg, 5));
        assert_eq!(a, b);
        assert_ne!(a, World::generate(&cfg, 6));
        let floors = a.scatterers.iter().filter(|s| s.kind == ScattererKind::Floor).count();
        assert!((300..500).contains(&floors), "{floors} floor points for 80 m^2 at 5/m^2");
        for s in &a.scatterers {
            let p = s.position;
            assert!((0..3).all(|i| p[i] >= a.room_min[i] - 1e-9 && p[i] <= a.room_max[i] + 1e-9));
            match s.kind {
                ScattererKind::Floor => assert!((p.z - a.room_min.z).abs() < 1e-12),
                ScattererKind::Ceiling => assert!((p.z - a.room_max.z).abs() < 1e-12),
                _ => {}
            }
            assert_eq!(a.scatterers[s.id as usize], *s);
        }
        let corners = a.scatterers.iter().filter(|s| s.kind == ScattererKind::CornerReflector).count();
        assert_eq!(corners, cfg.corner_reflectors);
    }

    #[test]
    fn bad_config_is_an_error() {
        let bad = WorldConfig { room_size_m: [1.0, 8.0, 4.0], ..WorldConfig::default() };
        assert!(bad.validate().is_err());
        let bad = WorldConfig { surface_reflectivity: [0.7, 0.1], ..WorldConfig::default() };
        assert!(bad.validate().is_err());
    }
}
