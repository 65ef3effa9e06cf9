//! Keeping only the holes and separate parts that the evidence supports.
//!
//! A coverage grid leaves a hole wherever land has too few points (ground hidden behind
//! buildings from every view, a sparse patch), and a separate part wherever a few stray points
//! gather; neither is a feature of the island. [`Coastline::retain_rings`] asks a judge about
//! every hole and every part but the largest ([`Coastline::rings_to_judge`]), fills the holes and
//! drops the parts it rejects, and measures the lengths again. The judge sees only geometry (a
//! polygon in the coastline's frame) and answers with point evidence, so this module stays pure:
//! `georef::evidence` judges by the cloud's votes (water points in a hole, land points in a part).

use super::{
    fractal_dimension, measure_lengths, Coastline, CoastlineConfig, CoastlineError, Island,
};
use geo::{Area, Centroid, Polygon};
use serde::Serialize;

/// What a judged ring is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RingKind {
    /// A hole (lagoon, pond, basin) inside an island.
    Hole,
    /// An island other than the largest.
    Part,
}

/// What a judge found inside a ring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct RingEvidence {
    /// Points inside that the masks call land.
    pub land_points: usize,
    /// Points inside that the masks call water.
    pub water_points: usize,
    /// Whether the ring stands: a hole stays a hole, a part stays a part.
    pub keep: bool,
}

/// One judged ring, in the coastline's frame (ENU metres for atoll's grids).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RingVerdict {
    /// Hole or part.
    pub kind: RingKind,
    /// Area enclosed by the ring, square metres.
    pub area_m2: f64,
    /// Centroid of the ring, metres (east, north).
    pub centre_m: [f64; 2],
    /// The judge's evidence and decision.
    #[serde(flatten)]
    pub evidence: RingEvidence,
}

impl Coastline {
    /// The rings [`Coastline::retain_rings`] decides on, in its order: for each island, largest
    /// first, its holes (each as a polygon of its own), then the island itself unless it is the
    /// largest.
    pub fn rings_to_judge(&self) -> Vec<(RingKind, Polygon<f64>)> {
        let mut rings = Vec::new();
        for (index, island) in self.islands.iter().enumerate() {
            for hole in island.polygon.interiors() {
                rings.push((RingKind::Hole, Polygon::new(hole.clone(), Vec::new())));
            }
            if index > 0 {
                rings.push((RingKind::Part, island.polygon.clone()));
            }
        }
        rings
    }

    /// Fills the holes and drops the parts whose `evidence` (one per ring of
    /// [`Coastline::rings_to_judge`], in its order) says they do not stand, and measures areas
    /// and lengths again (at `cfg`'s rulers; the cell size is the coastline's own). Returns one
    /// verdict per ring.
    ///
    /// ```
    /// use atoll::method::coastline::{trace, CoastlineConfig, RingEvidence, RingKind};
    /// use atoll::method::raster::{GridSpec, Raster};
    /// // A 60 × 60 m block of land (1 m cells, ENU metres) with a 10 × 10 m hole in it.
    /// let spec = GridSpec { origin_x_m: 0.0, origin_y_m: 0.0, cell_size_m: 1.0, cols: 80, rows: 80 };
    /// let mut field = Raster::filled(spec, 0.0f32);
    /// for r in 10..70 { for c in 10..70 {
    ///     if !(35..45).contains(&r) || !(35..45).contains(&c) { field.data[spec.index(c, r)] = 1.0; }
    /// } }
    /// let cfg = CoastlineConfig::default();
    /// let mut coast = trace(&field, &cfg).unwrap();
    /// assert_eq!(coast.rings_to_judge().len(), 1);
    /// // No water seen in the hole: it is a gap in the points, and is filled.
    /// let verdicts = coast.retain_rings(&cfg, &[RingEvidence::default()]).unwrap();
    /// assert_eq!(verdicts[0].kind, RingKind::Hole);
    /// assert!(coast.islands[0].polygon.interiors().is_empty());
    /// assert!((coast.area_m2() - 3600.0).abs() < 40.0);
    /// ```
    pub fn retain_rings(
        &mut self,
        cfg: &CoastlineConfig,
        evidence: &[RingEvidence],
    ) -> Result<Vec<RingVerdict>, CoastlineError> {
        let rings = self.rings_to_judge();
        if rings.len() != evidence.len() {
            return Err(CoastlineError::EvidenceCount {
                rings: rings.len(),
                evidence: evidence.len(),
            });
        }
        let verdicts: Vec<RingVerdict> = rings
            .iter()
            .zip(evidence)
            .map(|((kind, polygon), e)| verdict(*kind, polygon, *e))
            .collect();
        let mut next = verdicts.iter();
        let mut islands = Vec::with_capacity(self.islands.len());
        for (index, island) in std::mem::take(&mut self.islands).into_iter().enumerate() {
            let (exterior, holes) = island.polygon.into_inner();
            let kept_holes: Vec<_> = holes
                .into_iter()
                .filter(|_| next.next().is_some_and(|v| v.evidence.keep))
                .collect();
            if index > 0 && !next.next().is_some_and(|v| v.evidence.keep) {
                continue;
            }
            islands.push(Island::new(Polygon::new(exterior, kept_holes)));
        }
        islands.sort_by(|a, b| b.area_m2.total_cmp(&a.area_m2));
        let (lengths, headline) = measure_lengths(&islands, self.cell_size_m, cfg)?;
        self.islands = islands;
        self.fractal_dimension = fractal_dimension(&lengths);
        self.lengths = lengths;
        self.headline = headline;
        Ok(verdicts)
    }
}

fn verdict(kind: RingKind, polygon: &Polygon<f64>, evidence: RingEvidence) -> RingVerdict {
    let centre = polygon
        .exterior()
        .centroid()
        .map_or([f64::NAN; 2], |c| [c.x(), c.y()]);
    RingVerdict {
        kind,
        area_m2: Polygon::new(polygon.exterior().clone(), Vec::new()).unsigned_area(),
        centre_m: centre,
        evidence,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::coastline::trace;
    use crate::method::raster::{GridSpec, Raster};

    /// Two blocks (a large one with two holes, a small one apart), 1 m cells.
    fn coast() -> (Coastline, CoastlineConfig) {
        let spec = GridSpec {
            origin_x_m: 0.0,
            origin_y_m: 0.0,
            cell_size_m: 1.0,
            cols: 120,
            rows: 80,
        };
        let mut field = Raster::filled(spec, 0.0f32);
        for r in 10..70 {
            for c in 10..70 {
                let hole_a = (20..28).contains(&r) && (20..28).contains(&c);
                let hole_b = (45..55).contains(&r) && (45..55).contains(&c);
                if !hole_a && !hole_b {
                    field.data[spec.index(c, r)] = 1.0;
                }
            }
            if (30..45).contains(&r) {
                for c in 90..105 {
                    field.data[spec.index(c, r)] = 1.0;
                }
            }
        }
        let cfg = CoastlineConfig::default();
        (trace(&field, &cfg).unwrap(), cfg)
    }

    #[test]
    fn water_holes_stay_gaps_fill_and_unsupported_parts_go() {
        let (mut c, cfg) = coast();
        assert_eq!(c.islands.len(), 2);
        assert_eq!(c.islands[0].polygon.interiors().len(), 2);
        let before = c.area_m2();
        // Water seen in the hole east of x = 40 only; the small part has no land points.
        let evidence: Vec<RingEvidence> = c
            .rings_to_judge()
            .iter()
            .map(|(kind, p)| {
                let x = p.exterior().centroid().unwrap().x();
                let keep = match kind {
                    RingKind::Hole => x > 40.0,
                    RingKind::Part => false,
                };
                RingEvidence {
                    keep,
                    ..RingEvidence::default()
                }
            })
            .collect();
        assert!(c.retain_rings(&cfg, &evidence[1..]).is_err());
        let verdicts = c.retain_rings(&cfg, &evidence).unwrap();
        assert_eq!(verdicts.len(), 3);
        assert_eq!(
            verdicts.iter().filter(|v| v.kind == RingKind::Hole).count(),
            2
        );
        assert_eq!(c.islands.len(), 1);
        assert_eq!(c.islands[0].polygon.interiors().len(), 1);
        let filled: f64 = verdicts
            .iter()
            .filter(|v| v.kind == RingKind::Hole && !v.evidence.keep)
            .map(|v| v.area_m2)
            .sum();
        let dropped: f64 = verdicts
            .iter()
            .filter(|v| v.kind == RingKind::Part)
            .map(|v| v.area_m2)
            .sum();
        assert!((filled - 64.0).abs() < 8.0, "{filled}");
        assert!((c.area_m2() - (before + filled - dropped)).abs() < 1e-6);
        assert!(c.headline.length_m > 0.0);
        assert_eq!(c.lengths.len(), cfg.rulers_m.len());
    }

    #[test]
    fn keeping_everything_changes_nothing() {
        let (mut c, cfg) = coast();
        let before = c.clone();
        let keep = RingEvidence {
            keep: true,
            ..RingEvidence::default()
        };
        let verdicts = c.retain_rings(&cfg, &[keep; 3]).unwrap();
        assert_eq!(verdicts.len(), 3);
        assert_eq!(c, before);
    }
}
