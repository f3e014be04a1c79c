//! Scenes of analytic objects, their constructors, and exact ray queries.

use super::{Shape, Texture};
use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

/// Visibility tests accept a blocker this close to the target (relative to the distance) as
/// the target itself: rounding of `t` is ~1e-15 relative, scene features are ≫ 1e-9.
const VISIBLE_REL_TOL: f64 = 1e-9;

/// Default antialiasing: 3×3 stratified sub-samples per pixel. Averaging 9 rays brings a
/// checker edge to within ~1/9 of its box-filtered value, close to what a rasteriser with
/// bilinear texture filtering produces, while costing 9 rays per pixel.
pub const DEFAULT_SUBSAMPLES: u32 = 3;

/// Side of the checker squares on room walls (metres): 0.3 m seen from 2–3 m spans
/// 0.1–0.15 rad, 8–12 px at 512 columns and 4× that at 2048, coarse enough for bilinear
/// resampling of a 2048-wide mesh and fine enough for a 64 mm baseline to shift it visibly.
const WALL_CELL_M: f64 = 0.3;
/// Side of the floor checker squares (metres): the floor is seen at grazing angles, where
/// squares shrink, so it is coarser than the walls.
const FLOOR_CELL_M: f64 = 0.5;
/// Period of the smooth ceiling and sphere stripes (metres).
const STRIPE_PERIOD_M: f64 = 0.6;
/// Camera height above the floor in [`AnalyticScene::floor_and_objects`]: standing eye height.
pub const FLOOR_SCENE_CAMERA_HEIGHT_M: f64 = 1.6;
/// Half side of the open scene's square floor (metres). An infinite floor's squares shrink
/// below a pixel towards the horizon, where no two renderers agree; at 8 m a 1 m square still
/// spans 0.025 rad of elevation, 2 px at 256 rows and 8 px at 1024.
const OPEN_FLOOR_HALF_M: f64 = 8.0;
/// Side of the open scene's floor squares (metres), coarser than a room's for the same reason.
const OPEN_FLOOR_CELL_M: f64 = 1.0;

const WARM: [f32; 3] = [0.55, 0.32, 0.18];
const COOL: [f32; 3] = [0.12, 0.30, 0.55];
const LIGHT: [f32; 3] = [0.75, 0.72, 0.65];
const DARK: [f32; 3] = [0.10, 0.10, 0.12];
const GREEN: [f32; 3] = [0.15, 0.45, 0.15];
/// Linear sky colour for rays that hit nothing.
const SKY: [f32; 3] = [0.45, 0.62, 0.9];

/// One object: a shape with a texture on its surface coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Object {
    /// Geometry.
    pub shape: Shape,
    /// Linear-RGB texture.
    pub texture: Texture,
}

/// The nearest surface a ray meets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the (normalised) ray direction, scene units.
    pub t: f64,
    /// The hit point.
    pub point: DVec3,
    /// Linear RGB of the surface there.
    pub color: [f32; 3],
    /// Index of the object hit in [`AnalyticScene::objects`].
    pub object: usize,
}

/// A scene of analytic objects in the camera frame (X right, Y down, Z forward), scene units
/// in metres, rendered without lighting (surfaces show their texture colour).
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyticScene {
    /// The objects.
    pub objects: Vec<Object>,
    /// Linear RGB seen by rays that hit nothing.
    pub background: [f32; 3],
    /// Antialiasing: `k×k` stratified rays per pixel (≥ 1).
    pub subsamples: u32,
}

/// A checker with `cell` adjusted so an even number of squares fits around a circle of
/// `radius`, so the pattern has no seam where the angle wraps.
fn seamless_checker(radius: f64, cell: f64, a: [f32; 3], b: [f32; 3]) -> Texture {
    let around = TAU * radius;
    let n = (2.0 * (around / cell / 2.0).round()).max(2.0);
    Texture::Checker { cell: around / n, a, b }
}

impl AnalyticScene {
    /// A scene of `objects` with the default sky and antialiasing.
    pub fn new(objects: Vec<Object>) -> Self {
        Self { objects, background: SKY, subsamples: DEFAULT_SUBSAMPLES }
    }

    /// The same scene rendered with `k×k` rays per pixel (`k` ≥ 1; 1 = pixel centres only).
    pub fn with_subsamples(mut self, k: u32) -> Self {
        self.subsamples = k.max(1);
        self
    }

    /// A cylindrical room around the camera: wall `X² + Z² = radius²` (checker), floor
    /// `floor_below` below the camera (`Y = +floor_below`, checker), ceiling `ceiling_above`
    /// above it (`Y = −ceiling_above`, stripes). Exact when viewed from inside.
    pub fn cylinder_room(radius: f64, floor_below: f64, ceiling_above: f64) -> Self {
        Self::new(vec![
            Object {
                shape: Shape::Tube { centre: DVec2::ZERO, radius },
                texture: seamless_checker(radius, WALL_CELL_M, WARM, COOL),
            },
            Object {
                shape: Shape::Plane { normal: DVec3::Y, offset: floor_below },
                texture: Texture::Checker { cell: FLOOR_CELL_M, a: LIGHT, b: DARK },
            },
            Object {
                shape: Shape::Plane { normal: DVec3::Y, offset: -ceiling_above },
                texture: Texture::Stripes { period: STRIPE_PERIOD_M, a: LIGHT, b: COOL },
            },
        ])
    }

    /// The inside of the axis-aligned box `[min, max]` (which should contain the camera),
    /// checkered on every face.
    pub fn box_room(min: DVec3, max: DVec3) -> Self {
        Self::new(vec![Object {
            shape: Shape::Cuboid { min, max },
            texture: Texture::Checker { cell: WALL_CELL_M, a: WARM, b: COOL },
        }])
    }

    /// An open-air scene: a 16 m square checkered floor [`FLOOR_SCENE_CAMERA_HEIGHT_M`] below
    /// the camera, centred under it, and spheres and boxes standing on it 1.5–6 m away in
    /// several directions; the rest is sky.
    pub fn floor_and_objects() -> Self {
        let floor = FLOOR_SCENE_CAMERA_HEIGHT_M;
        let sphere = |x: f64, z: f64, r: f64| Object {
            shape: Shape::Sphere { centre: DVec3::new(x, floor - r, z), radius: r },
            texture: Texture::Stripes { period: STRIPE_PERIOD_M * r, a: WARM, b: LIGHT },
        };
        let cuboid = |x: f64, z: f64, half: f64, height: f64, a: [f32; 3]| Object {
            shape: Shape::Cuboid {
                min: DVec3::new(x - half, floor - height, z - half),
                max: DVec3::new(x + half, floor, z + half),
            },
            texture: Texture::Checker { cell: WALL_CELL_M, a, b: LIGHT },
        };
        Self::new(vec![
            Object {
                shape: Shape::Rect {
                    centre: DVec3::new(0.0, floor, 0.0),
                    half_u: DVec3::X * OPEN_FLOOR_HALF_M,
                    half_v: DVec3::Z * OPEN_FLOOR_HALF_M,
                },
                texture: Texture::Checker { cell: OPEN_FLOOR_CELL_M, a: LIGHT, b: GREEN },
            },
            sphere(0.3, 2.0, 0.5),
            sphere(-3.0, 3.5, 0.8),
            sphere(4.0, -4.0, 1.2),
            cuboid(1.6, 0.2, 0.4, 1.2, COOL),
            cuboid(-2.0, -2.5, 0.6, 2.4, WARM),
            cuboid(0.5, -5.5, 0.8, 1.8, DARK),
        ])
    }

    /// A box room ([`AnalyticScene::box_room`]'s bounds: floor 1.6 m below the camera, walls
    /// 2–3.5 m away) with five square floor-to-ceiling pillars 0.16–0.3 m wide, 0.9–1.6 m from
    /// the camera in several directions: thin near occluders in front of checkered walls,
    /// where a moved eye sees wall that the centre does not.
    pub fn pillar_room() -> Self {
        let (min, max) = (DVec3::new(-2.0, -1.2, -3.0), DVec3::new(3.5, 1.6, 2.5));
        let pillar = |x: f64, z: f64, half: f64, a: [f32; 3]| Object {
            shape: Shape::Cuboid {
                min: DVec3::new(x - half, min.y, z - half),
                max: DVec3::new(x + half, max.y, z + half),
            },
            texture: Texture::Stripes { period: STRIPE_PERIOD_M / 2.0, a, b: LIGHT },
        };
        let mut scene = Self::box_room(min, max);
        scene.objects.extend([
            pillar(0.25, 1.0, 0.1, DARK),
            pillar(-0.9, 0.6, 0.08, GREEN),
            pillar(1.1, -0.4, 0.15, DARK),
            pillar(-0.5, -1.5, 0.12, GREEN),
            pillar(0.6, -1.3, 0.1, WARM),
        ]);
        scene
    }

    /// The nearest hit of the ray `origin + t·dir` (any non-zero `dir`; `t` is measured along
    /// the normalised direction).
    pub fn intersect(&self, origin: DVec3, dir: DVec3) -> Option<Hit> {
        let dir = dir.try_normalize()?;
        let mut best: Option<(f64, DVec2, usize)> = None;
        for (i, o) in self.objects.iter().enumerate() {
            if let Some((t, uv)) = o.shape.intersect(origin, dir)
                && best.is_none_or(|(bt, _, _)| t < bt)
            {
                best = Some((t, uv, i));
            }
        }
        best.map(|(t, uv, object)| Hit {
            t,
            point: origin + dir * t,
            color: self.objects[object].texture.color(uv),
            object,
        })
    }

    /// Whether `point` (on a surface) is seen from `viewpoint`: nothing lies strictly between.
    /// Used to mask pixels disoccluded relative to the panorama centre, `viewpoint = 0`.
    pub fn visible_from(&self, viewpoint: DVec3, point: DVec3) -> bool {
        let dist = (point - viewpoint).length();
        if dist == 0.0 {
            return true;
        }
        self.intersect(viewpoint, point - viewpoint).is_none_or(|h| h.t >= dist * (1.0 - VISIBLE_REL_TOL))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_object_wins_and_occludes() {
        let s = AnalyticScene::floor_and_objects();
        // Aim at the centre of the first sphere (radius 0.5 resting on the floor).
        let centre = DVec3::new(0.3, 1.1, 2.0);
        let h = s.intersect(DVec3::ZERO, centre).unwrap();
        assert_eq!(h.object, 1);
        assert!(((h.point - centre).length() - 0.5).abs() < 1e-12);
        assert!((h.t - (centre.length() - 0.5)).abs() < 1e-12);
        // The floor behind that sphere is hidden from the origin but seen from the side.
        let behind = centre * (1.6 / 1.1);
        assert!(!s.visible_from(DVec3::ZERO, behind));
        assert!(s.visible_from(DVec3::new(-3.0, 0.0, 0.0), behind));
        assert!(s.visible_from(DVec3::ZERO, h.point));
        assert!(s.intersect(DVec3::ZERO, -DVec3::Y).is_none());
        assert!(s.intersect(DVec3::ZERO, DVec3::ZERO).is_none());
    }

    #[test]
    fn room_wall_checker_has_no_seam() {
        let Texture::Checker { cell, .. } = seamless_checker(2.0, 0.3, WARM, COOL) else {
            unreachable!("seamless_checker builds a checker")
        };
        let n = TAU * 2.0 / cell;
        assert!((n - n.round()).abs() < 1e-9 && (n.round() as u64).is_multiple_of(2));
    }
}
