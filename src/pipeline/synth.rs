//! `atoll synth` as one library call: a synthetic island scene written into a folder, built
//! beside it and renamed into place, so that a failure or a crash leaves no half-written scene
//! (and, when one is replaced, the previous one).

use crate::io::outline::{read_outline_file, OutlineFileError};
use crate::io::output::{OutputError, StagedFolder};
use crate::synth::{write_scene, Stage, SynthConfig, SynthError, Truth};
use std::path::{Path, PathBuf};

/// Why a scene could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SynthRunError {
    /// The configuration is out of range.
    #[error(transparent)]
    Config(SynthError),
    /// The outline could not be read.
    #[error(transparent)]
    Outline(#[from] OutlineFileError),
    /// The output folder cannot be listed.
    #[error("cannot read the output folder {}", path.display())]
    ListOutput {
        /// The folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The output folder holds files and replacing them was not allowed.
    #[error("the output folder {} is not empty; choose another", .0.display())]
    NotEmpty(PathBuf),
    /// The scene folder could not be staged or moved into place.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The scene could not be made.
    #[error("cannot make a scene from the outline {}", outline.display())]
    Scene {
        /// The outline file.
        outline: PathBuf,
        /// Why.
        #[source]
        source: SynthError,
    },
}

/// Writes the scene of the outline file `outline` (GeoJSON, lon/lat) made with `cfg` into the
/// folder `out`. A folder that holds files is refused unless `overwrite`. `command_line` is
/// recorded in `truth.json` and `synth.json`; `progress` gets `(stage, done, total)`.
///
/// ```no_run
/// use atoll::pipeline::synth::make_scene;
/// use atoll::synth::SynthConfig;
/// use std::path::Path;
/// let truth = make_scene(Path::new("samples/liberty/outline.geojson"), &SynthConfig::default(),
///                        Path::new("scene"), false, None, &|_, _, _| {})?;
/// println!("{:.0} m² of land", truth.areas.land_area_cells_m2);
/// # Ok::<(), atoll::pipeline::synth::SynthRunError>(())
/// ```
pub fn make_scene(
    outline: &Path,
    cfg: &SynthConfig,
    out: &Path,
    overwrite: bool,
    command_line: Option<&str>,
    progress: &(dyn Fn(Stage, usize, usize) + Sync),
) -> Result<Truth, SynthRunError> {
    cfg.validate()
        .map_err(|e| SynthRunError::Config(e.into()))?;
    let outline_lonlat = read_outline_file(outline)?;
    if out.exists() {
        let busy = std::fs::read_dir(out)
            .map_err(|source| SynthRunError::ListOutput {
                path: out.to_path_buf(),
                source,
            })?
            .next()
            .is_some();
        if busy && !overwrite {
            return Err(SynthRunError::NotEmpty(out.to_path_buf()));
        }
    }
    let staged = StagedFolder::create(out)?;
    let truth = write_scene(&outline_lonlat, cfg, staged.path(), command_line, progress).map_err(
        |source| SynthRunError::Scene {
            outline: outline.to_path_buf(),
            source,
        },
    )?;
    staged.commit()?;
    Ok(truth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_a_busy_folder_and_bad_settings_before_writing() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("scene");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        let outline = Path::new("samples/liberty/outline.geojson");
        let err = make_scene(
            outline,
            &SynthConfig::default(),
            &out,
            false,
            None,
            &|_, _, _| {},
        )
        .unwrap_err();
        assert!(matches!(err, SynthRunError::NotEmpty(_)), "{err}");
        let mut bad = SynthConfig::default();
        bad.orbit.frames = 0;
        let err = make_scene(outline, &bad, &out, true, None, &|_, _, _| {}).unwrap_err();
        assert!(matches!(err, SynthRunError::Config(_)), "{err}");
        assert!(out.join("notes.txt").is_file());
        let missing = tmp.path().join("none.geojson");
        let err = make_scene(
            &missing,
            &SynthConfig::default(),
            &out,
            true,
            None,
            &|_, _, _| {},
        )
        .unwrap_err();
        assert!(matches!(err, SynthRunError::Outline(_)), "{err}");
    }
}
