//! Pi-Long / VGGT-Long reconstruction folders.
//!
//! A folder holds `camera_poses.txt` (one row-major 4×4 camera-to-world matrix per line, OpenCV
//! axes, in the reconstruction's own similarity frame), the merged cloud
//! `pcd/combined_pcd.ply` and, for VGGT-Long, `intrinsic.txt` (`fx fy cx cy` per line, pixels at
//! the model's input size).

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;

use nalgebra::{Matrix3, Matrix4};

use crate::io::output::{OutputError, StagedOutput};
use crate::io::ply::{read_ply_file, write_ply};
use crate::io::{InputError, InputErrorKind};
use crate::method::camera::Pose;
use crate::method::cloud::PointCloud;

/// Camera poses file name inside a reconstruction folder.
pub const POSES_FILE: &str = "camera_poses.txt";
/// Merged cloud path inside a reconstruction folder.
pub const CLOUD_FILE: &str = "pcd/combined_pcd.ply";
/// Optional intrinsics file name inside a reconstruction folder.
pub const INTRINSICS_FILE: &str = "intrinsic.txt";

/// Tolerance on the last row of a pose matrix, which must be (0, 0, 0, 1).
const AFFINE_ROW_TOLERANCE: f64 = 1e-6;
/// Largest orthonormality error accepted in a pose's rotation block, after dividing out its
/// uniform scale: the largest entry of `QᵀQ − I`. Pi-Long writes float32-derived rotations (errors
/// near 1e-7, 1e-4 when printed with 4 decimals); a shear of 0.01 already gives 0.01.
pub const ROTATION_TOLERANCE: f64 = 1e-3;

/// Why a poses or intrinsics text file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum PosesError {
    /// The bytes could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// A line holds the wrong number of values.
    #[error("line {line}: expected {expected} numbers ({what}), found {found}")]
    WrongCount {
        /// Line number, from 1.
        line: usize,
        /// Values a line must hold.
        expected: usize,
        /// Values found.
        found: usize,
        /// What a line holds.
        what: &'static str,
    },
    /// A value does not parse as a number.
    #[error("line {line}, value {column}: {token:?} is not a number")]
    BadNumber {
        /// Line number, from 1.
        line: usize,
        /// Value position on the line, from 1.
        column: usize,
        /// The text found (cut to 64 characters).
        token: String,
    },
    /// A value is NaN or infinite.
    #[error("line {line}, value {column}: {value} is not finite")]
    NonFinite {
        /// Line number, from 1.
        line: usize,
        /// Value position on the line, from 1.
        column: usize,
        /// The value.
        value: f64,
    },
    /// A pose matrix's last row is not (0, 0, 0, 1).
    #[error(
        "line {line}: the last row is ({}, {}, {}, {}), not (0, 0, 0, 1); the file must hold \
         row-major camera-to-world matrices (is it column-major?)",
        row[0], row[1], row[2], row[3]
    )]
    NotAffine {
        /// Line number, from 1.
        line: usize,
        /// The last row found.
        row: [f64; 4],
    },
    /// A pose's rotation block is not a rotation (times one uniform scale).
    #[error(
        "line {line}: the rotation block (the upper-left 3×3) is {problem} (determinant {det:.6}, \
         orthonormality error {error:.2e} after dividing out a uniform scale, at most {} \
         accepted); camera-to-world poses must hold a proper rotation, optionally times one \
         positive scale",
        ROTATION_TOLERANCE
    )]
    NotARotation {
        /// Line number, from 1.
        line: usize,
        /// What is wrong, in words.
        problem: &'static str,
        /// Determinant of the block.
        det: f64,
        /// Largest entry of `QᵀQ − I`, `Q` the block divided by `|det|^(1/3)` (infinite when
        /// the block is singular).
        error: f64,
    },
    /// A focal length is not positive.
    #[error("line {line}: focal lengths fx = {fx}, fy = {fy} must be positive pixels")]
    BadFocal {
        /// Line number, from 1.
        line: usize,
        /// fx found.
        fx: f64,
        /// fy found.
        fy: f64,
    },
    /// The file has no data lines.
    #[error("the file holds no data lines ({0} per line expected), only blank or # comment lines")]
    Empty(&'static str),
}

/// A Pi-Long reconstruction: poses, merged cloud and optional intrinsics.
#[derive(Debug, Clone, PartialEq)]
pub struct Reconstruction {
    /// Camera-to-world pose of each frame, in the reconstruction's frame.
    pub poses: Vec<Pose>,
    /// The merged cloud, same frame.
    pub cloud: PointCloud,
    /// `[fx, fy, cx, cy]` per frame, pixels at the model's input size, when the folder had them.
    pub intrinsics: Option<Vec<[f64; 4]>>,
}

/// Parses lines of exactly `N` finite numbers, skipping blank lines and `#` comments.
/// Returns each row with its line number.
fn read_rows<const N: usize, R: BufRead>(
    r: R,
    what: &'static str,
) -> Result<Vec<(usize, [f64; N])>, PosesError> {
    let mut rows = Vec::new();
    for (i, line) in r.lines().enumerate() {
        let line_no = i + 1;
        let line = line?;
        let line = if line_no == 1 {
            line.strip_prefix('\u{feff}').unwrap_or(&line)
        } else {
            &line
        };
        let data = line.split('#').next().unwrap_or("");
        let tokens = data
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty());
        let mut row = [0.0; N];
        let mut found = 0;
        for (k, token) in tokens.enumerate() {
            let value = token.parse::<f64>().map_err(|_| PosesError::BadNumber {
                line: line_no,
                column: k + 1,
                token: token.chars().take(64).collect(),
            })?;
            if !value.is_finite() {
                return Err(PosesError::NonFinite {
                    line: line_no,
                    column: k + 1,
                    value,
                });
            }
            if let Some(slot) = row.get_mut(k) {
                *slot = value;
            }
            found += 1;
        }
        match found {
            0 => {}
            n if n == N => rows.push((line_no, row)),
            n => {
                return Err(PosesError::WrongCount {
                    line: line_no,
                    expected: N,
                    found: n,
                    what,
                })
            }
        }
    }
    if rows.is_empty() {
        return Err(PosesError::Empty(what));
    }
    Ok(rows)
}

/// Reads `camera_poses.txt`: one row-major 4×4 camera-to-world matrix per line (16 numbers
/// separated by spaces or commas), in the reconstruction's own units; blank lines, `#`
/// comments and a UTF-8 byte order mark are skipped. Each rotation block must be a proper
/// rotation, optionally times one positive uniform scale (a similarity, harmless: alignment
/// keeps only its rotation), within [`ROTATION_TOLERANCE`]; sheared, mirrored, unevenly scaled
/// or singular blocks are refused naming the line.
///
/// ```
/// use atoll::io::pilong::read_poses;
/// let text = "# frame 0\n1 0 0 2  0 1 0 3  0 0 1 4  0 0 0 1\n";
/// let poses = read_poses(text.as_bytes()).unwrap();
/// assert_eq!(poses[0].centre, nalgebra::Vector3::new(2.0, 3.0, 4.0));
/// ```
pub fn read_poses<R: BufRead>(r: R) -> Result<Vec<Pose>, PosesError> {
    read_rows::<16, _>(r, "a row-major 4×4 camera-to-world matrix")?
        .into_iter()
        .map(|(line, v)| {
            let last = [v[12], v[13], v[14], v[15]];
            let off = last[0]
                .abs()
                .max(last[1].abs())
                .max(last[2].abs())
                .max((last[3] - 1.0).abs());
            if off > AFFINE_ROW_TOLERANCE {
                return Err(PosesError::NotAffine { line, row: last });
            }
            let pose = Pose::from_matrix(&Matrix4::from_row_slice(&v));
            check_rotation(line, &pose.rotation)?;
            Ok(pose)
        })
        .collect()
}

/// Refuses a rotation block that is not `s·R` with `R` a proper rotation and `s > 0`: zero or
/// singular, mirrored (negative determinant), sheared or scaled unevenly along its axes.
fn check_rotation(line: usize, m: &Matrix3<f64>) -> Result<(), PosesError> {
    let det = m.determinant();
    let scale = det.abs().cbrt();
    let error = if scale > f64::MIN_POSITIVE && scale.is_finite() {
        let q = m / scale;
        (q.transpose() * q - Matrix3::identity()).amax()
    } else {
        f64::INFINITY
    };
    let problem = if !(error.is_finite() && scale > 1e-6 * m.amax()) {
        "singular (zero or flattened)"
    } else if det < 0.0 {
        "mirrored (a reflection)"
    } else if error > ROTATION_TOLERANCE {
        "sheared or scaled unevenly along its axes"
    } else {
        return Ok(());
    };
    Err(PosesError::NotARotation {
        line,
        problem,
        det,
        error,
    })
}

/// Writes poses in `camera_poses.txt` form: one line of 16 numbers per pose, row-major,
/// in shortest round-trip notation (reads back bit for bit).
///
/// ```
/// use atoll::method::camera::Pose;
/// use atoll::io::pilong::{read_poses, write_poses};
/// use nalgebra::{Matrix3, Vector3};
/// let pose = Pose { rotation: Matrix3::identity() * 0.1, centre: Vector3::new(1.0, -2.5, 1e-7) };
/// let mut out = Vec::new();
/// write_poses(&mut out, &[pose]).unwrap();
/// assert_eq!(read_poses(&out[..]).unwrap(), vec![pose]);
/// ```
pub fn write_poses<W: Write>(mut w: W, poses: &[Pose]) -> std::io::Result<()> {
    for pose in poses {
        let m = pose.to_matrix();
        let mut line = String::with_capacity(16 * 24);
        for row in 0..4 {
            for col in 0..4 {
                if !line.is_empty() {
                    line.push(' ');
                }
                line.push_str(&format!("{:e}", m[(row, col)]));
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    w.flush()
}

/// Reads `intrinsic.txt`: `fx fy cx cy` per line, pixels.
///
/// ```
/// use atoll::io::pilong::read_intrinsics;
/// let k = read_intrinsics("300 300 252 140\n".as_bytes()).unwrap();
/// assert_eq!(k, vec![[300.0, 300.0, 252.0, 140.0]]); // pixels
/// ```
pub fn read_intrinsics<R: BufRead>(r: R) -> Result<Vec<[f64; 4]>, PosesError> {
    read_rows::<4, _>(r, "fx fy cx cy")?
        .into_iter()
        .map(|(line, k)| {
            if k[0] > 0.0 && k[1] > 0.0 {
                Ok(k)
            } else {
                Err(PosesError::BadFocal {
                    line,
                    fx: k[0],
                    fy: k[1],
                })
            }
        })
        .collect()
}

fn open(path: &Path) -> Result<BufReader<File>, InputError> {
    File::open(path)
        .map(BufReader::new)
        .map_err(|e| InputError::new(path, e))
}

/// Reads a reconstruction folder: `camera_poses.txt`, `pcd/combined_pcd.ply` and, when present,
/// `intrinsic.txt` (one line per pose). Errors name the file at fault.
///
/// ```
/// use atoll::method::camera::Pose;
/// use atoll::method::cloud::PointCloud;
/// use atoll::io::pilong::{read_reconstruction_dir, write_reconstruction_dir, Reconstruction};
/// let dir = tempfile::tempdir().unwrap();
/// let rec = Reconstruction {
///     poses: vec![Pose::from_matrix(&nalgebra::Matrix4::identity())],
///     cloud: PointCloud { positions: vec![[0.0, 0.0, 5.0]], colors: Some(vec![[1, 2, 3]]) },
///     intrinsics: None,
/// };
/// write_reconstruction_dir(dir.path(), &rec).unwrap();
/// assert_eq!(read_reconstruction_dir(dir.path()).unwrap(), rec);
/// ```
pub fn read_reconstruction_dir(dir: &Path) -> Result<Reconstruction, InputError> {
    if !dir.is_dir() {
        return Err(InputError::new(dir, InputErrorKind::NotAFolder));
    }
    let poses_path = dir.join(POSES_FILE);
    let poses = read_poses(open(&poses_path)?).map_err(|e| InputError::new(&poses_path, e))?;
    let cloud = read_ply_file(&dir.join(CLOUD_FILE))?;
    let k_path = dir.join(INTRINSICS_FILE);
    let intrinsics = if k_path.exists() {
        let k = read_intrinsics(open(&k_path)?)
            .map_err(|e| InputError::new(&k_path, InputErrorKind::Intrinsics(e)))?;
        if k.len() != poses.len() {
            let kind = InputErrorKind::CountMismatch {
                found: k.len(),
                expected: poses.len(),
                what: "intrinsics lines for the camera poses",
            };
            return Err(InputError::new(&k_path, kind));
        }
        Some(k)
    } else {
        None
    };
    Ok(Reconstruction {
        poses,
        cloud,
        intrinsics,
    })
}

/// Writes a reconstruction folder in Pi-Long's layout (creating it and `pcd/` as needed),
/// atomically (staged, then renamed into place):
/// `camera_poses.txt`, `pcd/combined_pcd.ply` and `intrinsic.txt` when there are intrinsics.
/// The same reconstruction always gives the same bytes.
///
/// ```
/// # use atoll::method::camera::Pose;
/// # use atoll::method::cloud::PointCloud;
/// # use atoll::io::pilong::{write_reconstruction_dir, Reconstruction};
/// let dir = tempfile::tempdir().unwrap();
/// let rec = Reconstruction {
///     poses: vec![Pose::from_matrix(&nalgebra::Matrix4::identity())],
///     cloud: PointCloud::default(),
///     intrinsics: Some(vec![[300.0, 300.0, 252.0, 140.0]]), // pixels
/// };
/// write_reconstruction_dir(dir.path(), &rec).unwrap();
/// assert!(dir.path().join("pcd/combined_pcd.ply").is_file());
/// assert!(dir.path().join("intrinsic.txt").is_file());
/// ```
pub fn write_reconstruction_dir(dir: &Path, rec: &Reconstruction) -> Result<(), OutputError> {
    let mut out = StagedOutput::create(dir)?;
    write_reconstruction(&mut out, rec)?;
    out.commit().map(|_| ())
}

/// Stages the files of a Pi-Long folder ([`POSES_FILE`], [`CLOUD_FILE`] and, when known,
/// [`INTRINSICS_FILE`]) in `out`, beside whatever else the caller stages there; they land with
/// its commit.
pub fn write_reconstruction(
    out: &mut StagedOutput,
    rec: &Reconstruction,
) -> Result<(), OutputError> {
    out.write(POSES_FILE, |w| write_poses(w, &rec.poses))?;
    out.write(CLOUD_FILE, |w| write_ply(w, &rec.cloud))?;
    if let Some(k) = &rec.intrinsics {
        out.write(INTRINSICS_FILE, |w| {
            for [fx, fy, cx, cy] in k {
                writeln!(w, "{fx:e} {fy:e} {cx:e} {cy:e}")?;
            }
            Ok(())
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_poses(n: usize, seed: u64) -> Vec<Pose> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let axis = Vector3::new(rng.gen(), rng.gen(), rng.gen::<f64>() + 0.1).normalize();
                let angle = rng.gen_range(-3.0..3.0);
                let scale = rng.gen_range(0.01..100.0);
                Pose {
                    rotation: Rotation3::new(axis * angle).into_inner() * scale,
                    centre: Vector3::new(rng.gen(), rng.gen(), rng.gen()) * 1e3,
                }
            })
            .collect()
    }

    #[test]
    fn poses_round_trip_bit_for_bit() {
        let poses = random_poses(200, 3);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        write_poses(&mut a, &poses).unwrap();
        write_poses(&mut b, &poses).unwrap();
        assert_eq!(a, b);
        assert_eq!(read_poses(&a[..]).unwrap(), poses);
        assert_eq!(String::from_utf8(a).unwrap().lines().count(), 200);
    }

    #[test]
    fn reads_numpy_style_text_with_comments() {
        let text = "# poses\n\n1.000000000000000000e+00 0 0 0.5 0 1 0 0 0 0 1 0 0 0 0 1\n  \n\
                    1,0,0,0, 0,1,0,0, 0,0,1,-7.25e-01, 0,0,0,1 # trailing\n";
        let poses = read_poses(text.as_bytes()).unwrap();
        assert_eq!(poses.len(), 2);
        assert_eq!(poses[0].centre.x, 0.5);
        assert_eq!(poses[1].centre.z, -0.725);
    }

    #[test]
    fn bad_lines_name_the_line() {
        let ok = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1";
        let cases = [
            (
                format!("{ok}\n1 0 0 0 0 1 0 0 0 0 1 0\n"),
                "line 2: expected 16 numbers",
            ),
            (
                format!("\n\n{}\n", ok.replace("0 1 0", "0 x 0")),
                "line 3, value 6: \"x\"",
            ),
            (
                format!("{}\n", ok.replacen('0', "nan", 1)),
                "line 1, value 2: NaN is not finite",
            ),
            (format!("{}\n", ok.replacen('0', "inf", 1)), "not finite"),
            (
                "1 0 0 0 0 1 0 0 0 0 1 0 5 0 0 1\n".to_owned(),
                "line 1: the last row is (5, 0, 0, 1)",
            ),
            (
                "1 0.5 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n".to_owned(),
                "line 1: the rotation block (the upper-left 3×3) is sheared",
            ),
            (
                format!("{ok}\n-1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n"),
                "line 2: the rotation block (the upper-left 3×3) is mirrored",
            ),
            (
                "0 0 0 1 0 0 0 2 0 0 0 3 0 0 0 1\n".to_owned(),
                "line 1: the rotation block (the upper-left 3×3) is singular",
            ),
            (
                "1 0 0 0 0 1 0 0 0 0 0 0 0 0 0 1\n".to_owned(),
                "is singular",
            ),
            (
                "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n".to_owned(),
                "scaled unevenly",
            ),
            ("# nothing\n\n".to_owned(), "holds no data lines"),
            (String::new(), "holds no data lines"),
        ];
        for (text, needle) in cases {
            let e = read_poses(text.as_bytes()).unwrap_err();
            assert!(e.to_string().contains(needle), "{needle:?} not in {e}");
        }
        assert!(read_poses(&[0xff, 0xfe, b'1', b'\n'][..]).is_err());
        let e = read_intrinsics("300 0 1 1\n".as_bytes()).unwrap_err();
        assert!(matches!(e, PosesError::BadFocal { line: 1, .. }), "{e}");
    }

    #[test]
    fn rotations_within_float_precision_or_uniformly_scaled_pass_and_name_their_figures() {
        // A rotation printed with 4 decimals, times a uniform scale: accepted.
        let r = Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner() * 0.37;
        let row = |i: usize| format!("{:.4} {:.4} {:.4} 1", r[(i, 0)], r[(i, 1)], r[(i, 2)]);
        let text = format!("{} {} {} 0 0 0 1\n", row(0), row(1), row(2));
        let poses = read_poses(text.as_bytes()).unwrap();
        assert!((poses[0].rotation - r).amax() < 1e-4);
        // The paper's 0.5 shear: refused with its determinant and error.
        let e = read_poses("1 0.5 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n".as_bytes()).unwrap_err();
        match e {
            PosesError::NotARotation {
                line: 1,
                det,
                error,
                ..
            } => assert!((det - 1.0).abs() < 1e-12 && (error - 0.5).abs() < 1e-12),
            other => panic!("{other}"),
        }
        // A byte order mark before the first line is skipped.
        let text = format!("\u{feff}{}", "1 0 0 2 0 1 0 3 0 0 1 4 0 0 0 1\n");
        assert_eq!(read_poses(text.as_bytes()).unwrap()[0].centre.z, 4.0);
        let k = read_intrinsics("\u{feff}300 300 252 140\n".as_bytes()).unwrap();
        assert_eq!(k, vec![[300.0, 300.0, 252.0, 140.0]]);
    }

    #[test]
    fn folder_round_trip_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let n = 1000;
        let rec = Reconstruction {
            poses: random_poses(4, 1),
            cloud: PointCloud {
                positions: (0..n).map(|_| [rng.gen(), rng.gen(), rng.gen()]).collect(),
                colors: Some((0..n).map(|_| rng.gen()).collect()),
            },
            intrinsics: Some(vec![[300.5, 301.0, 252.0, 140.0]; 4]),
        };
        let root = dir.path().join("rec");
        write_reconstruction_dir(&root, &rec).unwrap();
        assert_eq!(read_reconstruction_dir(&root).unwrap(), rec);

        // Intrinsics must match the poses in number.
        std::fs::write(root.join(INTRINSICS_FILE), "300 300 252 140\n").unwrap();
        let e = read_reconstruction_dir(&root).unwrap_err();
        assert!(e.path.ends_with(INTRINSICS_FILE), "{e}");
        assert!(e.to_string().contains("found 1"), "{e}");
        std::fs::remove_file(root.join(INTRINSICS_FILE)).unwrap();
        assert_eq!(read_reconstruction_dir(&root).unwrap().intrinsics, None);

        // A bad poses line names the file and the line.
        std::fs::write(root.join(POSES_FILE), "1 2 3\n").unwrap();
        let e = read_reconstruction_dir(&root).unwrap_err().to_string();
        assert!(
            e.contains("camera_poses.txt") && e.contains("line 1"),
            "{e}"
        );

        // Missing pieces.
        std::fs::remove_file(root.join(CLOUD_FILE)).unwrap();
        write_poses(File::create(root.join(POSES_FILE)).unwrap(), &rec.poses).unwrap();
        let e = read_reconstruction_dir(&root).unwrap_err();
        assert!(
            e.path.ends_with(CLOUD_FILE) && matches!(e.kind, InputErrorKind::Io(_)),
            "{e}"
        );
        let e = read_reconstruction_dir(&dir.path().join("missing")).unwrap_err();
        assert!(matches!(e.kind, InputErrorKind::NotAFolder), "{e}");
    }
}
