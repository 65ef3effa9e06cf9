//! Only the island at the orbit's centre: the parts of a traced coastline that are another
//! island (a neighbour in view and in the masks) or the mainland's edge are set apart.
//!
//! A GES orbit keeps its point of interest at the image centre, so the island to measure is the
//! one the cameras look at ([`orbit_centre`]: where their optical axes meet the sea). The part of
//! the first traced coastline that holds that point is the island, with every part within
//! [`PartsConfig::join_gap_m`] of it (islets and piers the trace broke off); a part that runs
//! off the frame's border in most of the views that see it (the mainland's edge) is never the
//! island. Every other part is a [`Neighbour`]: its cells are taken out of the field before the
//! shore is refined, so it is in no product and no area. Pure computation.

pub use crate::method::camera::orbit_centre;
use crate::method::camera::{median_distance_m, Camera};
use crate::method::coastline::Coastline;
use crate::method::geodesy::LocalFrame;
use crate::method::raster::Raster;
use geo::{
    Area, BoundingRect, Centroid, Contains, Distance, Euclidean, MultiPolygon, Point, Polygon,
};
use nalgebra::Vector3;

/// Tuning of [`split_parts`].
#[derive(Debug, Clone, PartialEq)]
pub struct PartsConfig {
    /// Keep every part as the island's (no neighbours set apart).
    pub include_neighbours: bool,
    /// Parts nearer than this to the island's own part are the island's, metres (default 25).
    pub join_gap_m: f64,
    /// A part that crosses the frame's border in more than this share of the frames that see
    /// it is land beyond the view (default 0.5): never the island.
    pub max_border_share: f64,
    /// Set-apart parts nearer than this to each other are one neighbour, metres (default 100).
    pub cluster_gap_m: f64,
}

impl Default for PartsConfig {
    fn default() -> Self {
        PartsConfig {
            include_neighbours: false,
            join_gap_m: 25.0,
            max_border_share: 0.5,
            cluster_gap_m: 100.0,
        }
    }
}

/// Another island, or the mainland's edge, that the masks also call island.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Neighbour {
    /// Area of its traced part, m² (planar, local ENU).
    pub area_m2: f64,
    /// Its centroid, ENU metres.
    pub centre_enu_m: [f64; 2],
    /// Its centroid, WGS 84 longitude and latitude, degrees.
    pub centre_lonlat_deg: [f64; 2],
    /// Shortest distance from the island's outline to its outline, metres.
    pub distance_m: f64,
    /// Frames whose view holds some of its outline.
    pub frames_seen: usize,
    /// Share of those frames in which its outline runs off the frame's border (near 1 for the
    /// mainland's edge), its parts' shares weighted by their areas.
    pub border_share: f64,
    /// Traced parts it is made of (a sparse cloud breaks land into many).
    pub parts: usize,
}

/// The parts of `coast` split into the island's (their indices in `coast.islands`) and the
/// neighbours: the island is the part holding `centre` (ENU metres; the nearest part when none
/// holds it), never one that runs off the frame in most views (`cameras`, the sea at `sea_z_m`),
/// with every part within [`PartsConfig::join_gap_m`] of it.
///
/// ```
/// use atoll::method::coastline::{trace, CoastlineConfig};
/// use atoll::method::geodesy::{Geodetic, LocalFrame};
/// use atoll::method::georef::{split_parts, PartsConfig};
/// use atoll::method::raster::{GridSpec, Raster};
/// // Two 20 m squares 100 m apart on a 1 m grid (ENU metres); the orbit looks at the first.
/// let spec = GridSpec { origin_x_m: -50.0, origin_y_m: -50.0, cell_size_m: 1.0, cols: 200, rows: 100 };
/// let mut field = Raster::filled(spec, 0.0f32);
/// for r in 40..60 { for c in (40..60).chain(160..180) { field.data[spec.index(c, r)] = 1.0; } }
/// let coast = trace(&field, &CoastlineConfig { iso_level: 0.5, ..CoastlineConfig::default() }).unwrap();
/// let frame = LocalFrame::new(Geodetic { latitude_deg: 40.69, longitude_deg: -74.04, height_m: 0.0 });
/// let (keep, neighbours) = split_parts(&coast, [0.0, 0.0], &[], 0.0, &frame, &PartsConfig::default());
/// assert_eq!(keep.len(), 1);
/// assert_eq!(neighbours.len(), 1);
/// assert!((neighbours[0].distance_m - 100.0).abs() < 1.5); // metres between the outlines
/// ```
pub fn split_parts(
    coast: &Coastline,
    centre: [f64; 2],
    cameras: &[Camera],
    sea_z_m: f64,
    frame: &LocalFrame,
    cfg: &PartsConfig,
) -> (Vec<usize>, Vec<Neighbour>) {
    let parts: Vec<&Polygon<f64>> = coast.islands.iter().map(|i| &i.polygon).collect();
    if cfg.include_neighbours || parts.len() < 2 {
        return ((0..parts.len()).collect(), Vec::new());
    }
    let views: Vec<(usize, f64)> = parts
        .iter()
        .map(|p| border_views(p, cameras, sea_z_m))
        .collect();
    let beyond_view = |i: usize| views[i].0 > 0 && views[i].1 > cfg.max_border_share;
    let poi = Point::new(centre[0], centre[1]);
    let gap_to_poi = |i: usize| {
        if parts[i].contains(&poi) {
            0.0
        } else {
            Euclidean::distance(&poi, parts[i])
        }
    };
    let nearest = |in_view: bool| {
        (0..parts.len())
            .filter(|&i| !in_view || !beyond_view(i))
            .min_by(|&a, &b| gap_to_poi(a).total_cmp(&gap_to_poi(b)))
    };
    // The nearest part in view, unless it lies far from the point the orbit looks at (a quarter
    // of the cameras' distance): then the island runs off the frames itself, and the part that
    // holds the point (or the nearest) is the island all the same.
    let reach_m = 0.25 * median_distance_m(cameras, centre).unwrap_or(f64::INFINITY);
    let main = nearest(true)
        .filter(|&i| gap_to_poi(i) <= reach_m)
        .or_else(|| nearest(false))
        .unwrap_or(0);
    let mut keep = Vec::new();
    let mut apart = Vec::new();
    for (i, p) in parts.iter().enumerate() {
        let gap = if i == main {
            0.0
        } else {
            Euclidean::distance(*p, parts[main])
        };
        if i == main || (gap < cfg.join_gap_m && !beyond_view(i)) {
            keep.push(i);
        } else {
            apart.push((i, gap));
        }
    }
    // The set-apart parts that lie within `cluster_gap_m` of each other are one neighbour: a
    // sparse cloud breaks another island or the mainland into many parts.
    let mut group: Vec<usize> = (0..apart.len()).collect();
    fn root(g: &mut [usize], mut i: usize) -> usize {
        while g[i] != i {
            g[i] = g[g[i]];
            i = g[i];
        }
        i
    }
    let boxes: Vec<_> = apart
        .iter()
        .map(|(i, _)| parts[*i].bounding_rect())
        .collect();
    let near_boxes = |a: usize, b: usize| match (boxes[a], boxes[b]) {
        (Some(p), Some(q)) => {
            let dx = (p.min().x - q.max().x).max(q.min().x - p.max().x);
            let dy = (p.min().y - q.max().y).max(q.min().y - p.max().y);
            dx.max(dy) <= cfg.cluster_gap_m
        }
        _ => false,
    };
    for a in 0..apart.len() {
        for b in a + 1..apart.len() {
            if root(&mut group, a) != root(&mut group, b)
                && near_boxes(a, b)
                && Euclidean::distance(parts[apart[a].0], parts[apart[b].0]) <= cfg.cluster_gap_m
            {
                let (ra, rb) = (root(&mut group, a), root(&mut group, b));
                group[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut neighbours = Vec::new();
    for r in 0..apart.len() {
        let members: Vec<usize> = (0..apart.len())
            .filter(|&k| root(&mut group, k) == r)
            .collect();
        if members.is_empty() {
            continue;
        }
        let (mut area, mut cx, mut cy, mut share) = (0.0, 0.0, 0.0, 0.0);
        let (mut distance, mut seen) = (f64::INFINITY, 0usize);
        for &k in &members {
            let (i, gap) = apart[k];
            let a = parts[i].unsigned_area();
            let c = parts[i].centroid().map_or(centre, |c| [c.x(), c.y()]);
            area += a;
            cx += a * c[0];
            cy += a * c[1];
            share += a * views[i].1;
            distance = distance.min(gap);
            seen = seen.max(views[i].0);
        }
        let c = if area > 0.0 {
            [cx / area, cy / area]
        } else {
            centre
        };
        let g = frame.enu_to_geodetic(&Vector3::new(c[0], c[1], sea_z_m));
        neighbours.push(Neighbour {
            area_m2: area,
            centre_enu_m: c,
            centre_lonlat_deg: [g.longitude_deg, g.latitude_deg],
            distance_m: distance,
            frames_seen: seen,
            border_share: if area > 0.0 { share / area } else { 0.0 },
            parts: members.len(),
        });
    }
    neighbours.sort_by(|a, b| b.area_m2.total_cmp(&a.area_m2));
    (keep, neighbours)
}

/// How many frames see some of `part`'s exterior (at the sea's height), and the share of them
/// in which some of it falls outside the frame or behind the camera.
fn border_views(part: &Polygon<f64>, cameras: &[Camera], sea_z_m: f64) -> (usize, f64) {
    let ring = &part.exterior().0;
    let step = (ring.len() / 256).max(1);
    let (mut seen, mut crossing) = (0usize, 0usize);
    for cam in cameras {
        let (mut inside, mut outside) = (false, false);
        for c in ring.iter().step_by(step) {
            match cam.project(&Vector3::new(c.x, c.y, sea_z_m), 0.0) {
                Some(_) => inside = true,
                None => outside = true,
            }
        }
        if inside {
            seen += 1;
            crossing += usize::from(outside);
        }
    }
    let share = if seen > 0 {
        crossing as f64 / seen as f64
    } else {
        0.0
    };
    (seen, share)
}

/// The cells of `field` (ENU metres) inside `parts`, grown by `grow` cells: where a set-apart
/// part's land lies.
pub fn part_cells(field: &Raster<f32>, parts: &MultiPolygon<f64>, grow: usize) -> Vec<bool> {
    let fp = super::rasters::footprint::rasterize(parts, field.spec);
    let spec = field.spec;
    let mut out = vec![false; spec.len()];
    for r in 0..spec.rows {
        for c in 0..spec.cols {
            if fp.data[spec.index(c, r)] == 0 {
                continue;
            }
            for rr in r.saturating_sub(grow)..(r + grow + 1).min(spec.rows) {
                for cc in c.saturating_sub(grow)..(c + grow + 1).min(spec.cols) {
                    out[spec.index(cc, rr)] = true;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::camera::{Intrinsics, Pose};
    use crate::method::coastline::{trace, CoastlineConfig};
    use crate::method::geodesy::Geodetic;
    use crate::method::raster::GridSpec;
    use nalgebra::Matrix3;

    /// Twelve cameras on a 400 m circle, 250 m up, looking at `target`.
    fn orbit(target: [f64; 2]) -> Vec<Camera> {
        let t = Vector3::new(target[0], target[1], 0.0);
        (0..12)
            .map(|k| {
                let a = k as f64 / 12.0 * std::f64::consts::TAU;
                let centre = t + Vector3::new(400.0 * a.cos(), 400.0 * a.sin(), 250.0);
                let f = (t - centre).normalize();
                let r = f.cross(&Vector3::z()).normalize();
                Camera {
                    intrinsics: Intrinsics::from_vertical_fov(40.0, 640, 360),
                    pose: Pose {
                        rotation: Matrix3::from_columns(&[r, f.cross(&r), f]),
                        centre,
                    },
                }
            })
            .collect()
    }

    /// A 2 m field holding a 60 m square at (0, `island_y`), a larger 140 m square 300 m east
    /// of the origin, and the mainland: everything north of y = 450 m (to the field's edge).
    fn scene(island_y: f64) -> Coastline {
        let spec = GridSpec {
            origin_x_m: -1200.0,
            origin_y_m: -600.0,
            cell_size_m: 2.0,
            cols: 1200,
            rows: 1000,
        };
        let mut field = Raster::filled(spec, 0.0f32);
        for r in 0..spec.rows {
            for c in 0..spec.cols {
                let [x, y] = spec.cell_centre(c, r);
                let island = x.abs() < 30.0 && (y - island_y).abs() < 30.0;
                // The neighbour in three pieces 10 m apart, as a sparse cloud traces it.
                let neighbour = (x - 370.0).abs() < 70.0
                    && y.abs() < 70.0
                    && (x - 347.0).abs() > 5.0
                    && (x - 393.0).abs() > 5.0;
                let mainland = y > 450.0 && r + 1 < spec.rows && c > 0 && c + 1 < spec.cols;
                if island || neighbour || mainland {
                    field.data[spec.index(c, r)] = 1.0;
                }
            }
        }
        trace(
            &field,
            &CoastlineConfig {
                iso_level: 0.5,
                ..CoastlineConfig::default()
            },
        )
        .unwrap()
    }

    fn frame() -> LocalFrame {
        LocalFrame::new(Geodetic {
            latitude_deg: 40.69,
            longitude_deg: -74.04,
            height_m: 0.0,
        })
    }

    #[test]
    fn the_island_is_the_part_the_orbit_looks_at() {
        let coast = scene(0.0);
        assert_eq!(coast.islands.len(), 5);
        let cams = orbit([0.0, 0.0]);
        let centre = orbit_centre(&cams, 0.0).unwrap();
        let (keep, neighbours) = split_parts(
            &coast,
            centre,
            &cams,
            0.0,
            &frame(),
            &PartsConfig::default(),
        );
        assert_eq!(keep.len(), 1);
        let kept = coast.islands[keep[0]].polygon.unsigned_area();
        assert!((kept - 3600.0).abs() < 300.0, "{kept}");
        assert_eq!(neighbours.len(), 2);
        let mainland = neighbours.iter().find(|n| n.area_m2 > 1e5).unwrap();
        assert!(mainland.border_share > 0.5, "{mainland:?}");
        let other = neighbours.iter().find(|n| n.area_m2 < 1e5).unwrap();
        assert!((other.distance_m - 270.0).abs() < 3.0, "{other:?}");
        assert_eq!(other.parts, 3);
        assert!((other.centre_enu_m[0] - 370.0).abs() < 2.0, "{other:?}");
        assert!(other.frames_seen > 0);
        // Kept on request.
        let all = PartsConfig {
            include_neighbours: true,
            ..PartsConfig::default()
        };
        let (keep, neighbours) = split_parts(&coast, centre, &cams, 0.0, &frame(), &all);
        assert_eq!((keep.len(), neighbours.len()), (5, 0));
    }

    #[test]
    fn the_mainland_is_never_the_island() {
        // The orbit looks at the water between an island 390 m north and the mainland's edge,
        // nearer the mainland: the island is taken.
        let coast = scene(390.0);
        let cams = orbit([0.0, 440.0]);
        let (keep, neighbours) = split_parts(
            &coast,
            [0.0, 440.0],
            &cams,
            0.0,
            &frame(),
            &PartsConfig::default(),
        );
        assert_eq!(keep.len(), 1);
        assert!(coast.islands[keep[0]].polygon.unsigned_area() < 1e4);
        assert!(neighbours
            .iter()
            .any(|n| n.area_m2 > 1e5 && n.border_share > 0.5));
    }
}
