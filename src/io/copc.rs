//! `island.copc.laz`: the island points as a Cloud Optimized Point Cloud (COPC 1.0: LAS 1.4,
//! point format 6 or 7, LAZ in an octree of chunks a viewer streams level by level), written
//! through the `copc-rs` crate. The same points, colours, classes and CRS (the WKT with its
//! vertical part) as `island.laz` ([`crate::io::las`]).
//!
//! GPS time: COPC's point formats hold one; atoll's points have no acquisition time (a point is
//! seen in many frames), so it is 0 for every point, as in `island.laz`, and the header's
//! global encoding says nothing of it.

use super::las::{las_wkt, LasCloud, LasError, LasMeta, LAS_SCALE_M};
use las09::point::Classification;
use std::io::Cursor;

/// Why `island.copc.laz` could not be written.
#[derive(Debug, thiserror::Error)]
pub enum CopcError {
    /// The points or their metadata do not make a LAS file (the same checks as `island.laz`).
    #[error(transparent)]
    Las(#[from] LasError),
    /// The LAS header could not be built.
    #[error("building the COPC header: {0}")]
    Header(#[from] las09::Error),
    /// The COPC writer refused the points.
    #[error("writing the COPC octree: {0}")]
    Copc(#[from] copc_rs::Error),
    /// A point's values do not fit COPC's point format.
    #[error("point {index}: {message}")]
    Point {
        /// Index of the point.
        index: usize,
        /// What is wrong.
        message: String,
    },
}

/// Largest points per octree node (copc-rs's default).
const MAX_NODE_POINTS: i32 = 16_384;
/// Smallest points per octree node (copc-rs's default).
const MIN_NODE_POINTS: i32 = 256;
/// Margin round the points' bounds, metres (ten times the LAS scale).
const BOUNDS_MARGIN_M: f64 = 0.01;

/// The COPC file of `cloud` (coordinates in the CRS of `meta`, metres) as bytes. An empty cloud
/// has no octree: `None`.
///
/// ```
/// use atoll::io::copc::encode_copc;
/// use atoll::io::las::{LasCloud, LasMeta};
/// // A 20 × 20 grid of points 1 m apart, 2-3 m high, in WGS 84 / UTM zone 18N (metres).
/// let pts: Vec<[f64; 3]> = (0..400)
///     .map(|i| [580_000.0 + (i % 20) as f64, 4_504_000.0 + (i / 20) as f64, 2.0 + (i % 7) as f64 / 7.0])
///     .collect();
/// let bytes = encode_copc(&LasCloud::new(&pts), &LasMeta::new(32618)).unwrap().unwrap();
/// assert_eq!(&bytes[..4], b"LASF");
/// assert_eq!(&bytes[377..381], b"copc"); // the COPC info VLR's user id, first after the header
/// ```
pub fn encode_copc(cloud: &LasCloud, meta: &LasMeta) -> Result<Option<Vec<u8>>, CopcError> {
    let points = cloud.points_xy;
    if points.is_empty() {
        return Ok(None);
    }
    let wkt = las_wkt(meta)?;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (index, p) in points.iter().enumerate() {
        if p.iter().any(|v| !v.is_finite()) {
            return Err(LasError::NonFinite { index, value: *p }.into());
        }
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    // The octree's cube needs a real extent on every axis (a flat cloud has none in z), and a
    // margin: copc-rs builds it as centre ± half the extent, which rounding can put a hair inside
    // the outermost points (then refused as out of bounds).
    for k in 0..3 {
        if hi[k] - lo[k] < 1.0 {
            let mid = 0.5 * (lo[k] + hi[k]);
            (lo[k], hi[k]) = (mid - 0.5, mid + 0.5);
        }
        (lo[k], hi[k]) = (lo[k] - BOUNDS_MARGIN_M, hi[k] + BOUNDS_MARGIN_M);
    }
    let mut builder = las09::Builder::from((1, 4));
    builder.point_format = las09::point::Format::new(if cloud.colors.is_some() { 7 } else { 6 })?;
    builder.generating_software = format!("atoll {}", env!("CARGO_PKG_VERSION"));
    builder.system_identifier = "atoll island points".to_string();
    let t = |k: usize| las09::Transform {
        scale: LAS_SCALE_M,
        offset: (0.5 * (lo[k] + hi[k])).round(),
    };
    builder.transforms = las09::Vector {
        x: t(0),
        y: t(1),
        z: t(2),
    };
    builder.vlrs.push(las09::Vlr {
        user_id: "LASF_Projection".to_string(),
        record_id: 2112,
        description: "OGC WKT coordinate system".to_string(),
        data: wkt.into_bytes(),
    });
    let mut header = builder.into_header()?;
    // The octree's cube comes from the header's bounds, which grow with the points added (the
    // writer clears the counts): the two corners are enough.
    for corner in [lo, hi] {
        header.add_point(&las09::Point {
            x: corner[0],
            y: corner[1],
            z: corner[2],
            ..Default::default()
        });
    }

    let mut out = Cursor::new(Vec::new());
    {
        let mut writer =
            copc_rs::CopcWriter::new(&mut out, header, MIN_NODE_POINTS, MAX_NODE_POINTS)?;
        let mut converted = Vec::with_capacity(points.len());
        for (i, p) in points.iter().enumerate() {
            let class = cloud.classes.and_then(|c| c.get(i)).copied().unwrap_or(0);
            let classification = Classification::new(class).map_err(|e| CopcError::Point {
                index: i,
                message: e.to_string(),
            })?;
            converted.push(las09::Point {
                x: p[0],
                y: p[1],
                z: p[2],
                return_number: 1,
                number_of_returns: 1,
                gps_time: Some(0.0),
                color: cloud.colors.and_then(|c| c.get(i)).map(|c| las09::Color {
                    red: u16::from(c[0]) * 257,
                    green: u16::from(c[1]) * 257,
                    blue: u16::from(c[2]) * 257,
                }),
                classification,
                ..Default::default()
            });
        }
        let n = i32::try_from(converted.len()).unwrap_or(i32::MAX);
        writer.write(converted, n)?;
    }
    Ok(Some(out.into_inner()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_octree_holds_every_point_with_its_class_and_colour() {
        let pts: Vec<[f64; 3]> = (0..5000)
            .map(|i| {
                let a = i as f64 * 0.01;
                [
                    321_000.0 + 40.0 * a.cos(),
                    5_430_000.0 + 30.0 * a.sin(),
                    (i % 13) as f64,
                ]
            })
            .collect();
        let colors: Vec<[u8; 3]> = (0..5000).map(|i| [(i % 256) as u8, 100, 200]).collect();
        let classes: Vec<u8> = (0..5000).map(|i| if i % 2 == 0 { 2 } else { 9 }).collect();
        let cloud = LasCloud {
            colors: Some(&colors),
            classes: Some(&classes),
            ..LasCloud::new(&pts)
        };
        let bytes = encode_copc(&cloud, &LasMeta::new(32760)).unwrap().unwrap();
        let mut reader = copc_rs::CopcReader::new(Cursor::new(bytes)).unwrap();
        let read: Vec<las09::Point> = reader
            .points(copc_rs::LodSelection::All, copc_rs::BoundsSelection::All)
            .unwrap()
            .collect();
        assert_eq!(read.len(), pts.len());
        let ground = read
            .iter()
            .filter(|p| p.classification == Classification::Ground)
            .count();
        assert_eq!(ground, 2500);
        assert!(read
            .iter()
            .all(|p| p.color.is_some_and(|c| c.blue == 200 * 257)));
        assert!(encode_copc(&LasCloud::new(&[]), &LasMeta::new(32760))
            .unwrap()
            .is_none());
    }
}
