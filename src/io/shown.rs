//! How the products name the paths a user gave, so that no product carries the user's file
//! system: a relative path stays as given (it says where the input lies from where atoll ran,
//! and shows nothing above that folder but what the user typed), an absolute path is cut to
//! what lies below a known folder's parent (`liberty/masks`), else to its last component.
//!
//! Every product of `atoll run` and `atoll atlas` (`coastline.geojson`, `stac.json`,
//! `report.json`, `report.html`, `atlas.json`, `comparison.json`, `inference.json`) names paths
//! through these functions. Error messages (`FAILED.txt`, an atlas row's `message`) keep the
//! paths as given: they are for the person who ran atoll, to find the file.

use std::path::{Component, Path};

/// The name of a folder: its last component (`liberty` for `/home/u/samples/liberty` and for
/// `samples/liberty`); for `.` or `..`, the last component of the folder they stand for; an
/// empty string for the root or a folder that cannot be resolved.
///
/// ```
/// use atoll::io::shown::folder_name;
/// use std::path::Path;
/// assert_eq!(folder_name(Path::new("/home/u/samples/liberty")), "liberty");
/// assert_eq!(folder_name(Path::new("samples/liberty/")), "liberty");
/// ```
pub fn folder_name(path: &Path) -> String {
    let last = |p: &Path| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty())
    };
    last(path)
        .or_else(|| path.canonicalize().ok().as_deref().and_then(last))
        .unwrap_or_default()
}

/// How a product names `path`: as given when relative; when absolute, from the name of the
/// folder `within` down (`liberty/masks` for `/home/u/liberty/masks` within `/home/u/liberty`)
/// when it lies in that folder, else its last component only (`tracking.json`).
///
/// ```
/// use atoll::io::shown::shown_path;
/// use std::path::Path;
/// let scene = Path::new("/home/u/samples/liberty");
/// assert_eq!(shown_path(&scene.join("masks"), Some(scene)), "liberty/masks");
/// assert_eq!(shown_path(Path::new("/data/m.onnx"), Some(scene)), "m.onnx");
/// assert_eq!(shown_path(Path::new("samples/liberty/masks"), Some(scene)), "samples/liberty/masks");
/// ```
pub fn shown_path(path: &Path, within: Option<&Path>) -> String {
    if !is_rooted(path) {
        return path.display().to_string();
    }
    let below = within
        .filter(|w| is_rooted(w))
        .and_then(|w| w.parent().map(|parent| (w, parent)))
        .and_then(|(w, parent)| path.starts_with(w).then_some(parent))
        .and_then(|parent| path.strip_prefix(parent).ok())
        .filter(|rel| rel.components().all(|c| matches!(c, Component::Normal(_))));
    match below {
        Some(rel) if !rel.as_os_str().is_empty() => rel.display().to_string(),
        _ => folder_name(path),
    }
}

/// Whether `path` starts at a root or a drive (absolute, or `\dir` on Windows).
fn is_rooted(path: &Path) -> bool {
    path.is_absolute() || path.has_root()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absolute_paths_lose_everything_above_the_scene() {
        let scene = Path::new("/home/u/samples/liberty");
        let tracking = scene.join("footage/tracking.json");
        assert_eq!(
            shown_path(&tracking, Some(scene)),
            "liberty/footage/tracking.json"
        );
        assert_eq!(shown_path(scene, Some(scene)), "liberty");
        // Outside the scene, or without one: the last component.
        assert_eq!(
            shown_path(Path::new("/home/u/other/masks"), Some(scene)),
            "masks"
        );
        assert_eq!(shown_path(&tracking, None), "tracking.json");
        // A relative scene says nothing of where an absolute path lies.
        let relative = Path::new("samples/liberty");
        assert_eq!(shown_path(&tracking, Some(relative)), "tracking.json");
        // `..` inside an absolute path is not cut around.
        let up = Path::new("/home/u/samples/liberty/../x/masks");
        assert_eq!(shown_path(up, Some(scene)), "masks");
        // Relative paths are as given.
        assert_eq!(
            shown_path(Path::new("../s/masks"), Some(scene)),
            "../s/masks"
        );
    }

    #[test]
    fn folder_names_of_dots_are_the_folders_they_stand_for() {
        let here = std::env::current_dir().unwrap();
        let want = here.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(folder_name(Path::new(".")), want);
        assert_eq!(folder_name(Path::new("/")), "");
        assert_eq!(folder_name(Path::new("/a/b/")), "b");
    }
}
