//! Point clouds: positions and optional colours.

pub mod cell_grid;
pub mod kdtree;
pub mod outliers;

/// A point cloud. Positions are in the cloud's own frame (reconstruction units before
/// alignment, local ENU metres after); colours are 8-bit sRGB when the source had them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// x, y, z of each point.
    pub positions: Vec<[f32; 3]>,
    /// Red, green, blue of each point, same length as `positions` when present.
    pub colors: Option<Vec<[u8; 3]>>,
}

impl PointCloud {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The points whose `keep` flag is set, colours included.
    ///
    /// ```
    /// use atoll::method::cloud::PointCloud;
    /// let c = PointCloud { positions: vec![[0.0; 3], [1.0; 3]], colors: None };
    /// assert_eq!(c.select(&[false, true]).positions, vec![[1.0; 3]]);
    /// ```
    pub fn select(&self, keep: &[bool]) -> PointCloud {
        let positions = self
            .positions
            .iter()
            .zip(keep)
            .filter(|(_, k)| **k)
            .map(|(p, _)| *p)
            .collect();
        let colors = self.colors.as_ref().map(|c| {
            c.iter()
                .zip(keep)
                .filter(|(_, k)| **k)
                .map(|(p, _)| *p)
                .collect()
        });
        PointCloud { positions, colors }
    }
}
