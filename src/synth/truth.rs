//! Ground truth of a synthetic scene, written as `truth.json`.

use super::orbit::OrbitGeometry;
use super::SynthConfig;
use crate::method::align::Sim3;
use crate::method::geodesy::Geodetic;
use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3, Vector4};
use rand::Rng;
use serde::Serialize;

/// A random similarity (ENU → reconstruction): scale log-uniform in `scale_range`, rotation
/// uniform (a normalised Gaussian quaternion), translation Gaussian with standard deviation
/// `scale · spread_m` per axis (`spread_m` in source units, metres for ENU).
///
/// ```
/// use atoll::synth::noise::{rng_for, Stream};
/// use atoll::synth::truth::random_similarity;
/// let s = random_similarity(&mut rng_for(1, Stream::Similarity, 0), [0.01, 100.0], 500.0);
/// assert!((0.01..=100.0).contains(&s.scale));
/// assert!((s.rotation.determinant() - 1.0).abs() < 1e-12);
/// ```
pub fn random_similarity(rng: &mut impl Rng, scale_range: [f64; 2], spread_m: f64) -> Sim3 {
    let [lo, hi] = scale_range;
    let scale = (lo.ln() + rng.gen::<f64>() * (hi.ln() - lo.ln()))
        .exp()
        .clamp(lo, hi);
    let mut g = || super::noise::normal(rng);
    let q = Vector4::new(g(), g(), g(), g())
        .try_normalize(1e-12)
        .unwrap_or_else(Vector4::w);
    let rotation: Rotation3<f64> = UnitQuaternion::from_quaternion(Quaternion::from(q)).into();
    let translation = Vector3::new(g(), g(), g()) * scale * spread_m;
    Sim3 {
        scale,
        rotation: rotation.into_inner(),
        translation,
    }
}

/// A similarity as written in `truth.json`: `y = scale · rotation · x + translation`, rotation
/// row-major.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct SimilarityRecord {
    /// Uniform scale.
    pub scale: f64,
    /// Rotation matrix, rows.
    pub rotation: [[f64; 3]; 3],
    /// Translation.
    pub translation: [f64; 3],
}

impl From<&Sim3> for SimilarityRecord {
    fn from(s: &Sim3) -> SimilarityRecord {
        let r = &s.rotation;
        SimilarityRecord {
            scale: s.scale,
            rotation: [0, 1, 2].map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]),
            translation: [s.translation.x, s.translation.y, s.translation.z],
        }
    }
}

impl SimilarityRecord {
    /// The similarity.
    pub fn to_sim3(&self) -> Sim3 {
        let r = &self.rotation;
        Sim3 {
            scale: self.scale,
            rotation: nalgebra::Matrix3::from_fn(|i, j| r[i][j]),
            translation: Vector3::from(self.translation),
        }
    }
}

/// Counts of the reconstruction's points at each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct PointStats {
    /// Rays cast (model-size pixels × frames).
    pub rays: u64,
    /// Rays that met the world within the maximum range.
    pub hits: u64,
    /// Points above the confidence threshold.
    pub confident: u64,
    /// Points written (after thinning).
    pub kept: u64,
    /// Written points on land, buildings, piers, a neighbouring island or the mainland.
    pub kept_island: u64,
    /// Written points on the sea.
    pub kept_sea: u64,
    /// Written floaters.
    pub kept_floaters: u64,
    /// Written points on a neighbouring island or the mainland (also in `kept_island`).
    #[serde(skip_serializing_if = "is_zero")]
    pub kept_other_land: u64,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

impl PointStats {
    /// Adds another frame's counts.
    pub fn add(&mut self, o: &PointStats) {
        self.rays += o.rays;
        self.hits += o.hits;
        self.confident += o.confident;
        self.kept += o.kept;
        self.kept_island += o.kept_island;
        self.kept_sea += o.kept_sea;
        self.kept_floaters += o.kept_floaters;
        self.kept_other_land += o.kept_other_land;
    }
}

/// Areas and lengths of the truth, m² and m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Areas {
    /// Area of the heightfield cells labelled land or building: what the scene shows as land.
    pub land_area_cells_m2: f64,
    /// Area of pier cells (island in the masks, outside the outline).
    pub pier_area_cells_m2: f64,
    /// Planar area of the outline in the local ENU plane.
    pub outline_planar_area_m2: f64,
    /// Planar perimeter of the outline in the ENU plane (every ring).
    pub outline_planar_perimeter_m: f64,
    /// Geodesic (WGS 84) area of the lon/lat outline.
    pub outline_geodesic_area_m2: f64,
    /// Geodesic (WGS 84) perimeter of the lon/lat outline (every ring).
    pub outline_geodesic_perimeter_m: f64,
}

/// A neighbouring island as recorded in `truth.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NeighbourTruth {
    /// Planar area of its outline in the ENU plane, m².
    pub area_m2: f64,
    /// Area of its heightfield cells, m².
    pub cells_area_m2: f64,
    /// Centroid of its outline, ENU metres (east, north).
    pub centroid_enu_m: [f64; 2],
    /// That centroid, geodetic (the point at ENU z = 0).
    pub centroid: Geodetic,
    /// Water gap to the island: the nearest distance between the two outlines, metres.
    pub distance_m: f64,
    /// Distance between the two outlines' centroids, metres.
    pub centre_distance_m: f64,
    /// Bearing from the island's centroid to the neighbour's, degrees clockwise from north.
    pub bearing_deg: f64,
}

/// The mainland as recorded in `truth.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MainlandTruth {
    /// Water gap from the island's outline to the coast (nearest), metres.
    pub distance_m: f64,
    /// Direction from the island to the mainland, degrees clockwise from north.
    pub bearing_deg: f64,
    /// The coast is the line `normal_enu · (east, north) = coast_offset_m`, metres.
    pub coast_offset_m: f64,
    /// Unit vector (east, north) towards the mainland.
    pub normal_enu: [f64; 2],
    /// Ground height at the coast, metres above the sea.
    pub shore_height_m: f64,
    /// Rise of the ground per metre inland (dimensionless).
    pub slope: f64,
    /// Height of the flat top, metres above the sea.
    pub height_m: f64,
}

impl From<&super::surroundings::Mainland> for MainlandTruth {
    fn from(m: &super::surroundings::Mainland) -> MainlandTruth {
        MainlandTruth {
            distance_m: m.gap_m,
            bearing_deg: m.bearing_deg,
            coast_offset_m: m.coast_offset_m,
            normal_enu: m.normal,
            shore_height_m: m.shore_height_m,
            slope: m.slope,
            height_m: m.height_m,
        }
    }
}

/// Everything known about a synthetic scene.
#[derive(Debug, Clone, Serialize)]
pub struct Truth {
    /// The command line that made the scene, when it came from the CLI.
    pub command_line: Option<String>,
    /// atoll's version.
    pub atoll_version: String,
    /// The seed.
    pub seed: u64,
    /// Origin of the local ENU frame (the outline's centroid, height 0).
    pub origin: Geodetic,
    /// Areas and perimeters.
    pub areas: Areas,
    /// Heightfield cell size, metres.
    pub cell_size_m: f64,
    /// Heightfield size, cells (east, north).
    pub grid_cells: [usize; 2],
    /// Shore and peak ground heights, and the highest surface, metres above the sea.
    pub heights_m: [f64; 3],
    /// Buildings and piers placed.
    pub boxes: [usize; 2],
    /// Neighbouring islands in view (island in the masks, not in `areas`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub neighbours: Vec<NeighbourTruth>,
    /// The mainland in view (island in the masks, not in `areas`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mainland: Option<MainlandTruth>,
    /// With a depth bias: where the reconstruction's sea comes out after a Sim(3) alignment onto
    /// the cameras, metres above the true sea (−depth bias × the mean camera altitude; exact
    /// for a point without noise or drift, whatever its ray).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth_bias_sea_shift_m: Option<f64>,
    /// The orbit.
    pub orbit: OrbitGeometry,
    /// Frames, image size and model size (width, height).
    pub frames: usize,
    /// Rendered image size, pixels.
    pub image_size: [u32; 2],
    /// Model input size, pixels.
    pub model_size: [u32; 2],
    /// The similarity from ENU metres to the reconstruction's frame.
    pub enu_to_reconstruction: SimilarityRecord,
    /// Point counts.
    pub points: PointStats,
    /// Per-frame dilation bias of the masks, pixels (positive grows the island).
    pub mask_bias_px: Vec<f64>,
    /// Per-frame number of false blobs drawn on the water.
    pub mask_false_blobs: Vec<usize>,
    /// Fraction of island pixels per clean mask, per frame (the surroundings included).
    pub mask_coverage: Vec<f64>,
    /// With a neighbour or a mainland: the fraction of each clean mask's pixels that show them,
    /// per frame.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub mask_surroundings_coverage: Vec<f64>,
    /// The configuration as given.
    pub config: SynthConfig,
    /// The configuration used (errors zeroed with `clean`).
    pub effective_config: SynthConfig,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::noise::{rng_for, Stream};

    #[test]
    fn record_round_trip_and_scale_spread() {
        let s = random_similarity(&mut rng_for(4, Stream::Similarity, 0), [0.01, 100.0], 300.0);
        let r = SimilarityRecord::from(&s);
        assert_eq!(r.rotation[0][1], s.rotation[(0, 1)]);
        assert_eq!(r.to_sim3(), s);
        assert!(
            (s.rotation.transpose() * s.rotation - nalgebra::Matrix3::identity()).norm() < 1e-12
        );
        // Scales spread over the range (log-uniform).
        let scales: Vec<f64> = (0..200)
            .map(|i| {
                random_similarity(&mut rng_for(i, Stream::Similarity, 0), [0.01, 100.0], 1.0).scale
            })
            .collect();
        assert!(scales.iter().any(|s| *s < 0.1) && scales.iter().any(|s| *s > 10.0));
    }
}
