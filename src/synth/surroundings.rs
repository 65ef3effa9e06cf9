//! What lies round the island in a synthetic world: a neighbouring island (a rotated, scaled copy
//! of the outline at a given shore-to-shore gap, rasterised with terrain like the island) and a
//! mainland (the land beyond a straight coast, handled analytically by the ray caster so that it
//! reaches every frame's border whatever the raster's size).
//!
//! Both are land to the masks (a text-prompted segmenter asked for "island" marks them too) and to
//! the reconstruction, and neither is part of the truth's outline or area.

use super::{MainlandConfig, NeighbourConfig};
use geo::{
    AffineOps, AffineTransform, Area, Centroid, Coord, Distance, Euclidean, MultiPolygon, Point,
    Translate,
};
use nalgebra::Vector3;

/// Unit vector (east, north) of a bearing in degrees clockwise from north.
fn bearing_vector(bearing_deg: f64) -> [f64; 2] {
    let b = bearing_deg.to_radians();
    [b.sin(), b.cos()]
}

/// A neighbouring island as placed in the ENU plane.
#[derive(Debug, Clone, PartialEq)]
pub struct Neighbour {
    /// Its outline, ENU metres: the island's outline turned by 180° about its centroid, scaled
    /// to the configured area fraction and moved along the bearing.
    pub outline_enu: MultiPolygon<f64>,
    /// Planar area of that outline, m².
    pub area_m2: f64,
    /// Centroid of that outline, ENU metres (east, north).
    pub centroid_enu_m: [f64; 2],
    /// Nearest distance between the two outlines (the water gap, shore to shore), metres.
    pub gap_m: f64,
    /// Distance between the two outlines' centroids, metres.
    pub centre_distance_m: f64,
    /// Bearing from the island's centroid to the neighbour's, degrees clockwise from north.
    pub bearing_deg: f64,
}

/// Places the neighbour of `cfg` beside the island `outline` (ENU metres): its centroid goes along
/// the bearing from the island's centroid, at the distance where the nearest gap between the two
/// outlines is `cfg.distance_m` (bisection to a millimetre). `None` when the outline is empty.
///
/// ```
/// use atoll::synth::surroundings::place_neighbour;
/// use atoll::synth::NeighbourConfig;
/// use geo::{polygon, MultiPolygon};
/// let sq = MultiPolygon(vec![polygon![(x: -50.0, y: -50.0), (x: 50.0, y: -50.0),
///                                     (x: 50.0, y: 50.0), (x: -50.0, y: 50.0)]]);
/// let cfg = NeighbourConfig { distance_m: 300.0, ..NeighbourConfig::default() }; // due east
/// let n = place_neighbour(&sq, &cfg).unwrap();
/// assert!((n.gap_m - 300.0).abs() < 0.01); // metres of water between the shores
/// assert!((n.centroid_enu_m[0] - 400.0).abs() < 0.01 && n.centroid_enu_m[1].abs() < 1e-6);
/// assert!((n.area_m2 - 10_000.0).abs() < 1e-6); // the same size (area fraction 1)
/// ```
pub fn place_neighbour(outline: &MultiPolygon<f64>, cfg: &NeighbourConfig) -> Option<Neighbour> {
    let c = outline.centroid()?;
    let scale = cfg.area_fraction.sqrt();
    // Turned by 180° and scaled about the island's centroid.
    let copy = outline.affine_transform(&AffineTransform::new(
        -scale,
        0.0,
        c.x() * (1.0 + scale),
        0.0,
        -scale,
        c.y() * (1.0 + scale),
    ));
    let [ux, uy] = bearing_vector(cfg.bearing_deg);
    let reach = |mp: &MultiPolygon<f64>| {
        mp.iter()
            .flat_map(|p| p.exterior().coords())
            .map(|q| (q.x - c.x()).hypot(q.y - c.y()))
            .fold(0.0, f64::max)
    };
    let moved = |d: f64| copy.translate(d * ux, d * uy);
    let gap = |mp: &MultiPolygon<f64>| {
        mp.iter()
            .map(|p| Euclidean::distance(outline, p))
            .fold(f64::INFINITY, f64::min)
    };
    // At `hi` the copy's disc (about the moved centroid) lies `distance_m` beyond the island's.
    let (mut lo, mut hi) = (0.0, reach(outline) + reach(&copy) + cfg.distance_m);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if gap(&moved(mid)) < cfg.distance_m {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-4 {
            break;
        }
    }
    let outline_enu = moved(hi);
    let centroid = outline_enu.centroid().unwrap_or(Point::new(c.x(), c.y()));
    Some(Neighbour {
        area_m2: outline_enu.unsigned_area(),
        gap_m: gap(&outline_enu),
        centroid_enu_m: [centroid.x(), centroid.y()],
        centre_distance_m: (centroid.x() - c.x()).hypot(centroid.y() - c.y()),
        bearing_deg: cfg.bearing_deg.rem_euclid(360.0),
        outline_enu,
    })
}

/// Which face of the mainland a ray met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MainlandFace {
    /// The shore's wall, at the coast (only when the shore height is above 0).
    Wall,
    /// The slope rising inland from the coast.
    Slope,
    /// The flat top inland.
    Top,
}

/// The mainland: all land beyond the straight coast `normal · (x, y) = coast_offset_m`, rising
/// from the shore height at the coast with a constant slope to a flat top. It is the solid
/// `s ≥ 0, 0 ≤ z ≤ shore + slope·s, z ≤ height` with `s = normal · (x, y) − coast_offset_m`, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mainland {
    /// Unit vector (east, north) pointing from the island towards the mainland.
    pub normal: [f64; 2],
    /// The coast is the line `normal · (x, y) = coast_offset_m`, ENU metres.
    pub coast_offset_m: f64,
    /// Ground height at the coast, metres above the sea.
    pub shore_height_m: f64,
    /// Rise of the ground per metre inland (dimensionless).
    pub slope: f64,
    /// Height of the flat top, metres above the sea.
    pub height_m: f64,
    /// Bearing of `normal`, degrees clockwise from north.
    pub bearing_deg: f64,
    /// Nearest distance from the island's outline to the coast, metres.
    pub gap_m: f64,
}

impl Mainland {
    /// The mainland of `cfg` beside the island `outline` (ENU metres): the coast runs
    /// perpendicular to the bearing, `cfg.distance_m` beyond the outline's farthest point along
    /// it (so the nearest water gap is exactly that). `shore_height_m` is the island's.
    ///
    /// ```
    /// use atoll::synth::surroundings::Mainland;
    /// use atoll::synth::MainlandConfig;
    /// use geo::{polygon, MultiPolygon};
    /// let sq = MultiPolygon(vec![polygon![(x: -50.0, y: -50.0), (x: 50.0, y: -50.0),
    ///                                     (x: 50.0, y: 50.0), (x: -50.0, y: 50.0)]]);
    /// let cfg = MainlandConfig { distance_m: 600.0, ..MainlandConfig::default() }; // north
    /// let m = Mainland::new(&sq, &cfg, 2.0);
    /// assert_eq!(m.height_at(0.0, 649.0), None); // sea: 599 m north of the shore
    /// assert_eq!(m.height_at(0.0, 660.0), Some(3.0)); // metres: 2 + 0.1 × 10
    /// ```
    pub fn new(outline: &MultiPolygon<f64>, cfg: &MainlandConfig, shore_height_m: f64) -> Mainland {
        let normal = bearing_vector(cfg.bearing_deg);
        let far = outline
            .iter()
            .flat_map(|p| p.exterior().coords())
            .map(|q: &Coord<f64>| normal[0] * q.x + normal[1] * q.y)
            .fold(f64::NEG_INFINITY, f64::max);
        Mainland {
            normal,
            coast_offset_m: far.max(0.0) + cfg.distance_m,
            shore_height_m,
            slope: cfg.slope,
            height_m: cfg.height_m,
            bearing_deg: cfg.bearing_deg.rem_euclid(360.0),
            gap_m: cfg.distance_m,
        }
    }

    /// Distance inland from the coast of the ENU point (x, y), metres (negative at sea).
    pub fn inland_m(&self, x: f64, y: f64) -> f64 {
        self.normal[0] * x + self.normal[1] * y - self.coast_offset_m
    }

    /// Ground height at (x, y), metres above the sea, or `None` over the sea.
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        let s = self.inland_m(x, y);
        (s >= 0.0).then(|| (self.shore_height_m + self.slope * s).min(self.height_m))
    }

    /// The first hit of the ray `o + t·d` (t ≥ 0, ENU metres) with the mainland's solid: the ray
    /// parameter and the face. Exact: the solid is convex (four half-spaces, clipped in turn).
    pub fn intersect(&self, o: &Vector3<f64>, d: &Vector3<f64>) -> Option<(f64, MainlandFace)> {
        let (s0, sd) = (
            self.inland_m(o.x, o.y),
            self.normal[0] * d.x + self.normal[1] * d.y,
        );
        // Each face as `a + b·t ≥ 0` inside the solid.
        let faces = [
            (MainlandFace::Wall, s0, sd),
            (
                MainlandFace::Slope,
                self.shore_height_m + self.slope * s0 - o.z,
                self.slope * sd - d.z,
            ),
            (MainlandFace::Top, self.height_m - o.z, -d.z),
            // Above the sea plane.
            (MainlandFace::Top, o.z, d.z),
        ];
        // Cyrus–Beck: the ray is inside over [max of the entries, min of the exits].
        let (mut t_in, mut t_out, mut face) = (0.0f64, f64::INFINITY, MainlandFace::Top);
        for (f, a, b) in faces {
            if b == 0.0 {
                if a < 0.0 {
                    return None;
                }
            } else if b > 0.0 {
                if -a / b > t_in {
                    t_in = -a / b;
                    face = f;
                }
            } else {
                t_out = t_out.min(-a / b);
            }
        }
        (t_in <= t_out).then_some((t_in, face))
    }

    /// Unit outward normal of a face (ENU).
    pub fn face_normal(&self, face: MainlandFace) -> Vector3<f64> {
        let [nx, ny] = self.normal;
        match face {
            MainlandFace::Wall => Vector3::new(-nx, -ny, 0.0),
            MainlandFace::Slope => {
                Vector3::new(-self.slope * nx, -self.slope * ny, 1.0).normalize()
            }
            MainlandFace::Top => Vector3::z(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geo::{polygon, Contains};

    fn square() -> MultiPolygon<f64> {
        MultiPolygon(vec![
            polygon![(x: -60.0, y: -40.0), (x: 60.0, y: -40.0), (x: 60.0, y: 40.0), (x: -60.0, y: 40.0)],
        ])
    }

    #[test]
    fn neighbour_keeps_the_gap_the_area_and_the_bearing() {
        for (bearing, fraction, gap) in [(90.0, 1.0, 1000.0), (215.0, 0.5, 120.0), (0.0, 2.0, 10.0)]
        {
            let cfg = NeighbourConfig {
                distance_m: gap,
                bearing_deg: bearing,
                area_fraction: fraction,
            };
            let n = place_neighbour(&square(), &cfg).unwrap();
            assert!((n.gap_m - gap).abs() < 0.01, "{bearing}: {}", n.gap_m);
            assert!((n.area_m2 - fraction * 9600.0).abs() < 1e-6 * 9600.0);
            let [x, y] = n.centroid_enu_m;
            let b = x.atan2(y).to_degrees().rem_euclid(360.0);
            assert!(
                (b - bearing).abs() < 1e-6 || (b - bearing).abs() > 359.99,
                "{b}"
            );
            assert!(!n.outline_enu.contains(&Point::new(0.0, 0.0)));
        }
    }

    #[test]
    fn mainland_rays_match_the_height_profile() {
        let m = Mainland::new(
            &square(),
            &MainlandConfig {
                distance_m: 300.0,
                bearing_deg: 90.0,
                height_m: 20.0,
                slope: 0.1,
            },
            2.0,
        );
        assert!((m.coast_offset_m - 360.0).abs() < 1e-9);
        // Straight down: the ground height or nothing.
        for x in [350.0, 361.0, 400.0, 800.0] {
            let hit = m.intersect(&Vector3::new(x, 5.0, 100.0), &Vector3::new(0.0, 0.0, -1.0));
            match m.height_at(x, 5.0) {
                None => assert_eq!(hit, None),
                Some(h) => assert!((hit.unwrap().0 - (100.0 - h)).abs() < 1e-9, "{x}"),
            }
        }
        // Oblique rays from above the island: the hit point lies on the surface.
        for k in 0..200 {
            let o = Vector3::new(0.0, 0.0, 300.0);
            let target = Vector3::new(300.0 + 3.0 * k as f64, -100.0 + k as f64, 0.0);
            let d = target - o;
            if let Some((t, face)) = m.intersect(&o, &d) {
                let p = o + t * d;
                let h = m.height_at(p.x + 1e-9, p.y).unwrap();
                assert!(p.z <= h + 1e-6 && p.z >= -1e-9, "{k} {face:?} {p} {h}");
                if face != MainlandFace::Wall {
                    assert!((p.z - h).abs() < 1e-6, "{k} {face:?} {p} {h}");
                }
            } else {
                assert!(m.inland_m(target.x, target.y) < 0.0, "{k}");
            }
        }
        // A horizontal ray at wall height enters through the wall.
        let (t, face) = m
            .intersect(&Vector3::new(0.0, 0.0, 1.0), &Vector3::new(1.0, 0.0, -1e-9))
            .unwrap();
        assert_eq!(face, MainlandFace::Wall);
        assert!((t - 360.0).abs() < 1e-6);
    }
}
