//! The PLY writer: Pi-Long's layout, binary little endian `float x, y, z` and `uchar red,
//! green, blue` when the cloud has colours.

use std::io::Write;

use crate::method::cloud::PointCloud;

/// Writes `cloud` as binary little endian PLY: `float x, y, z`, plus `uchar red, green, blue`
/// when it has colours (Pi-Long's layout). The same cloud always gives the same bytes.
/// Fails with `InvalidInput` when the colours do not match the positions in number.
///
/// ```
/// use atoll::method::cloud::PointCloud;
/// use atoll::io::ply::{read_ply, write_ply};
/// let cloud = PointCloud { positions: vec![[0.5, -1.0, 2.0]], colors: None };
/// let mut bytes = Vec::new();
/// write_ply(&mut bytes, &cloud).unwrap();
/// assert!(bytes.starts_with(b"ply\nformat binary_little_endian 1.0\n"));
/// assert_eq!(read_ply(&bytes[..]).unwrap(), cloud);
/// ```
pub fn write_ply<W: Write>(w: W, cloud: &PointCloud) -> std::io::Result<()> {
    let colors = match &cloud.colors {
        Some(c) if c.len() != cloud.positions.len() => {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "cloud has {} colours for {} points",
                    c.len(),
                    cloud.positions.len()
                ),
            ))
        }
        c => c.as_deref(),
    };
    let points = cloud
        .positions
        .iter()
        .enumerate()
        .map(|(i, &p)| (p, colors.map(|c| c[i])));
    write_ply_points(w, cloud.positions.len() as u64, colors.is_some(), points)
}

/// Writes `count` points from `points` (position, and colour when `colors`) as [`write_ply`]
/// does, without holding the cloud: a cloud of any size is written in a few megabytes. Fails
/// with `InvalidInput` when `points` yields another number of points than `count`, or a colour
/// that does not match `colors`.
///
/// ```
/// use atoll::io::ply::{read_ply, write_ply_points};
/// let mut bytes = Vec::new();
/// let points = (0..3).map(|i| ([i as f32, 0.0, 1.0], Some([i as u8, 0, 0])));
/// write_ply_points(&mut bytes, 3, true, points).unwrap();
/// let cloud = read_ply(&bytes[..]).unwrap();
/// assert_eq!(cloud.positions[2], [2.0, 0.0, 1.0]);
/// assert_eq!(cloud.colors.unwrap()[1], [1, 0, 0]);
/// ```
pub fn write_ply_points<W: Write>(
    mut w: W,
    count: u64,
    colors: bool,
    points: impl IntoIterator<Item = ([f32; 3], Option<[u8; 3]>)>,
) -> std::io::Result<()> {
    let invalid = |what: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, what);
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {count}\n\
         property float x\nproperty float y\nproperty float z\n"
    );
    if colors {
        header.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    header.push_str("end_header\n");
    w.write_all(header.as_bytes())?;
    const CHUNK: usize = 1 << 16;
    let mut buf = Vec::with_capacity(CHUNK * 15);
    let mut written = 0u64;
    for (p, c) in points {
        if written == count {
            return Err(invalid(format!("more than the {count} points declared")));
        }
        for v in p {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        match (colors, c) {
            (true, Some(c)) => buf.extend_from_slice(&c),
            (false, None) => {}
            _ => {
                return Err(invalid(format!(
                    "point {written}: colour does not match the layout"
                )))
            }
        }
        written += 1;
        if buf.len() >= CHUNK * 12 {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    if written != count {
        return Err(invalid(format!(
            "{written} points for the {count} declared"
        )));
    }
    w.write_all(&buf)?;
    w.flush()
}
