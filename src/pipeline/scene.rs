//! A scene folder as `atoll run` and `atoll atlas` take it: `footage/` (the GES tracking export,
//! optionally frames), `reconstruction/` and `masks/`.

use std::path::{Path, PathBuf};

/// A scene folder that is not laid out as one.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The path is not a folder.
    #[error("{}: not a scene folder (expected footage/, reconstruction/ and masks/ inside)", .0.display())]
    NotAScene(PathBuf),
    /// The footage folder cannot be listed.
    #[error("{}: cannot list the footage folder", footage.display())]
    ListFootage {
        /// The footage folder.
        footage: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The footage folder holds no JSON file.
    #[error("{}: no GES tracking JSON found (export it with \"3D Camera Tracking (JSON)\")", .0.display())]
    NoTracking(PathBuf),
    /// The footage folder holds several JSON files, none named `tracking.json`.
    #[error("{}: {count} JSON files and no tracking.json; name the export tracking.json", footage.display())]
    SeveralTracking {
        /// The footage folder.
        footage: PathBuf,
        /// How many JSON files it holds.
        count: usize,
    },
}

/// The tracking JSON of a footage folder: `tracking.json`, or the only `.json` file there.
pub fn find_tracking(footage: &Path) -> Result<PathBuf, SceneError> {
    let preferred = footage.join("tracking.json");
    if preferred.is_file() {
        return Ok(preferred);
    }
    let entries = std::fs::read_dir(footage).map_err(|source| SceneError::ListFootage {
        footage: footage.to_path_buf(),
        source,
    })?;
    let mut jsons: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("json"))
        })
        .collect();
    jsons.sort();
    match jsons.len() {
        1 => Ok(jsons.remove(0)),
        0 => Err(SceneError::NoTracking(footage.to_path_buf())),
        count => Err(SceneError::SeveralTracking {
            footage: footage.to_path_buf(),
            count,
        }),
    }
}
