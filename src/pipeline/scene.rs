//! A scene folder as `atoll run` and `atoll atlas` take it: `footage/` (the GES tracking export,
//! optionally frames), `reconstruction/` and `masks/`.

use crate::io::frames::FRAME_EXTENSIONS;
use crate::io::ges::Tracking;
use crate::io::pilong::POSES_FILE;
use crate::method::consistency::project::{match_project, ProjectCheckConfig, ProjectMatch};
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
    /// A stage input is missing and there is no model to make it from the frames.
    #[error(
        "{}: no {}/ and no model {} to make it from the frames",
        scene.display(),
        input.folder(),
        model.display()
    )]
    NoModel {
        /// The scene folder.
        scene: PathBuf,
        /// The missing input.
        input: SceneInput,
        /// The model looked for.
        model: PathBuf,
    },
}

/// An input of a scene that a model stage can make from its frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneInput {
    /// `reconstruction/`, made by `atoll reconstruct`.
    Reconstruction,
    /// `masks/`, made by `atoll segment`.
    Masks,
}

impl SceneInput {
    /// The input's folder name in a scene (and in a run's output folder).
    pub fn folder(self) -> &'static str {
        match self {
            SceneInput::Reconstruction => "reconstruction",
            SceneInput::Masks => "masks",
        }
    }

    /// The model that makes it, in the scene's `models/` folder.
    pub fn default_model(self) -> &'static str {
        match self {
            SceneInput::Reconstruction => "reconstruct.onnx",
            SceneInput::Masks => "segment.onnx",
        }
    }

    /// Whether the scene holds it: a Pi-Long pose file, or at least one mask file (image or
    /// COCO JSON).
    pub fn present(self, scene: &Path) -> bool {
        let dir = scene.join(self.folder());
        match self {
            SceneInput::Reconstruction => dir.join(POSES_FILE).is_file(),
            SceneInput::Masks => has_files(&dir, &["png", "jpg", "jpeg", "json"]),
        }
    }
}

/// Where a run takes a scene input from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum InputSource {
    /// The scene's own folder (also when there are no frames to make it from: the measurement
    /// then names what is missing).
    InScene(PathBuf),
    /// To be made from `frames` with `model` into `out`.
    Make {
        /// The scene's frames.
        frames: PathBuf,
        /// The model.
        model: PathBuf,
        /// Where the made input goes: `OUT/reconstruction` or `OUT/masks`.
        out: PathBuf,
    },
}

/// Where the input comes from for a run of `scene` into `out`: the scene's folder when it is
/// there, else made from the scene's frames with `model` (default `SCENE/models/NAME.onnx`).
///
/// ```
/// use atoll::pipeline::{input_source, InputSource, SceneInput};
/// use std::path::Path;
/// let scene = Path::new("samples/liberty");
/// let from = input_source(scene, SceneInput::Masks, None, Path::new("out")).unwrap();
/// assert_eq!(from, InputSource::InScene(scene.join("masks")));
/// ```
pub fn input_source(
    scene: &Path,
    input: SceneInput,
    model: Option<&Path>,
    out: &Path,
) -> Result<InputSource, SceneError> {
    let in_scene = scene.join(input.folder());
    if input.present(scene) {
        return Ok(InputSource::InScene(in_scene));
    }
    let model = model
        .map(Path::to_path_buf)
        .unwrap_or_else(|| scene.join("models").join(input.default_model()));
    match scene_frames(scene) {
        Some(frames) if model.is_file() => Ok(InputSource::Make {
            frames,
            model,
            out: out.join(input.folder()),
        }),
        Some(_) => Err(SceneError::NoModel {
            scene: scene.to_path_buf(),
            input,
            model,
        }),
        None => Ok(InputSource::InScene(in_scene)),
    }
}

/// `footage/frames/`, else `footage/` itself, when it holds images.
fn scene_frames(scene: &Path) -> Option<PathBuf> {
    let footage = scene.join("footage");
    [footage.join("frames"), footage]
        .into_iter()
        .find(|d| has_files(d, &FRAME_EXTENSIONS))
}

/// Whether `dir` holds a file with one of `extensions` (any case).
fn has_files(dir: &Path, extensions: &[&str]) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.flatten().any(|e| {
            let p = e.path();
            p.is_file()
                && p.extension()
                    .and_then(|x| x.to_str())
                    .is_some_and(|x| extensions.iter().any(|e| x.eq_ignore_ascii_case(e)))
        })
    })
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

/// The Google Earth Studio project beside a tracking export: `orbit.esp` in its folder, or the
/// only `.esp` there; `None` when there is none or several.
pub fn find_project(tracking: &Path) -> Option<PathBuf> {
    let footage = tracking.parent()?;
    let preferred = footage.join("orbit.esp");
    if preferred.is_file() {
        return Some(preferred);
    }
    let mut esps: Vec<PathBuf> = std::fs::read_dir(footage)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x.eq_ignore_ascii_case("esp")))
        .collect();
    if esps.len() > 1 {
        log::warn!(
            "{}: {} projects (.esp) and no orbit.esp; the tracking is not checked against one",
            footage.display(),
            esps.len()
        );
    }
    (esps.len() == 1).then(|| esps.remove(0))
}

/// Compares `tracking` with the project beside its file (see [`find_project`]): `None` when
/// there is none, or it cannot be read (a warning says so). The caller refuses a shift
/// ([`crate::method::consistency::project::check_project`]); a project that fits at no shift is warned
/// about here.
pub fn match_tracking_project(
    tracking_path: &Path,
    tracking: &Tracking,
    config: &ProjectCheckConfig,
) -> Option<(PathBuf, ProjectMatch)> {
    let path = find_project(tracking_path)?;
    let project = match crate::io::esp::read_esp_file(&path) {
        Ok(p) => p,
        Err(e) => {
            log::warn!("{e:#}; the tracking is not checked against the project");
            return None;
        }
    };
    let tracked: Vec<_> = tracking.frames.iter().map(|f| f.coordinate).collect();
    let planned: Vec<_> = (0..project.rendered_frames())
        .map(|i| project.frame(i).position)
        .collect();
    let found = match_project(&tracked, &planned, config)?;
    if found.frames[0] != found.frames[1] {
        log::warn!(
            "{}: {} frames, the project {} renders {}; the first {} are compared",
            tracking_path.display(),
            found.frames[0],
            path.display(),
            found.frames[1],
            found.frames_compared
        );
    }
    if !found.fits() && !found.shifted() {
        log::warn!(
            "{}: its cameras lie a median {:.1} m from the project {}'s (tolerance {:.1} m): the \
             project may have been edited after the render, or describes another one",
            tracking_path.display(),
            found.median_distance_m,
            path.display(),
            found.tolerance_m
        );
    }
    Some((path, found))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_are_taken_made_or_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let scene = tmp.path().join("scene");
        let out = tmp.path().join("out");
        std::fs::create_dir_all(scene.join("footage/frames")).unwrap();
        // No frames: the scene's folder, for the measurement to say it is missing.
        let from = input_source(&scene, SceneInput::Masks, None, &out).unwrap();
        assert_eq!(from, InputSource::InScene(scene.join("masks")));
        std::fs::write(scene.join("footage/frames/0001.PNG"), b"").unwrap();
        let err = input_source(&scene, SceneInput::Masks, None, &out).unwrap_err();
        assert!(matches!(
            err,
            SceneError::NoModel {
                input: SceneInput::Masks,
                ..
            }
        ));
        assert!(err.to_string().contains("no masks/ and no model"), "{err}");
        std::fs::create_dir_all(scene.join("models")).unwrap();
        std::fs::write(scene.join("models/segment.onnx"), b"").unwrap();
        let from = input_source(&scene, SceneInput::Masks, None, &out).unwrap();
        assert_eq!(
            from,
            InputSource::Make {
                frames: scene.join("footage/frames"),
                model: scene.join("models/segment.onnx"),
                out: out.join("masks"),
            }
        );
        std::fs::create_dir_all(scene.join("masks")).unwrap();
        std::fs::write(scene.join("masks/0001.png"), b"").unwrap();
        assert!(SceneInput::Masks.present(&scene));
        assert!(!SceneInput::Reconstruction.present(&scene));
    }
}
