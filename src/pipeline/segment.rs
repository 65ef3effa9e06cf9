//! `atoll segment` as one library call: a binary segmentation ONNX model run on every frame,
//! one island mask PNG per frame (named after the frame) in one output folder.

use crate::infer::{InferError, Segmenter, SessionConfig};
use crate::io::frames::{frames_size, list_frames, read_frame, to_tensor, FrameError};
use crate::io::masks::write_mask;
use crate::io::output::{OutputError, StagedOutput};
use crate::io::report::InferenceRecord;
use crate::method::segment::{logits_to_mask, SegmentConfig, SegmentError};
use crate::pipeline::{commit_model_run, ModelRun};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why a segmentation run failed.
#[derive(Debug, thiserror::Error)]
pub enum SegmentRunError {
    /// A setting is out of range.
    #[error(transparent)]
    Config(#[from] crate::setting::ConfigError),
    /// A frame could not be listed or read (the error names it).
    #[error(transparent)]
    Frames(#[from] FrameError),
    /// Two frames would give masks of one name.
    #[error("{}: two frames share the name {stem:?} (e.g. .png and .jpg); keep one", path.display())]
    DuplicateName {
        /// The second frame of that name.
        path: PathBuf,
        /// The shared file stem.
        stem: String,
    },
    /// The model could not be loaded or run.
    #[error(transparent)]
    Infer(#[from] InferError),
    /// The model's logits could not be turned into a mask.
    #[error("{}: reading the model's logits", frame.display())]
    Logits {
        /// The frame.
        frame: PathBuf,
        /// Why.
        #[source]
        source: SegmentError,
    },
    /// The mask folder could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The mask file name of every frame (`<stem>.png`); two frames of one stem are an error.
pub(crate) fn mask_names(paths: &[PathBuf]) -> Result<Vec<String>, SegmentRunError> {
    let mut names = HashSet::new();
    let mut mask_names = Vec::with_capacity(paths.len());
    for p in paths {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let name = format!("{stem}.png");
        if !names.insert(name.clone()) {
            return Err(SegmentRunError::DuplicateName {
                path: p.clone(),
                stem,
            });
        }
        mask_names.push(name);
    }
    Ok(mask_names)
}

/// Segments every frame of `frames` with `model_path` into mask PNGs in `out` (one per frame, at
/// the frame's size, named after it; all land together or none); returns the inference record
/// also written there as `inference.json`. `progress` gets (frames done, frames in all).
pub fn segment_folder(
    frames: &Path,
    model_path: &Path,
    out: &Path,
    cfg: &SegmentConfig,
    session: &SessionConfig,
    progress: &dyn Fn(u64, u64),
) -> Result<InferenceRecord, SegmentRunError> {
    cfg.validate()?;
    session.validate()?;
    let paths = list_frames(frames)?;
    let (fw, fh) = frames_size(&paths)?;
    let mask_names = mask_names(&paths)?;
    let mut model = Segmenter::load(model_path, session)?;
    let (mw, mh) = cfg
        .input_size
        .or(model.fixed_size())
        .unwrap_or((fw as usize, fh as usize));
    let mut output = StagedOutput::create(out)?;
    let mut model_s = 0.0;
    progress(0, paths.len() as u64);
    for (i, (path, name)) in paths.iter().zip(&mask_names).enumerate() {
        let img = read_frame(path)?;
        let mut t = to_tensor(&img, mw, mh);
        cfg.normalise(&mut t.chw);
        let start = Instant::now();
        let logits = model.logits(t.chw, mw, mh)?;
        model_s += start.elapsed().as_secs_f64();
        let mask = logits_to_mask(
            &logits.data,
            logits.width,
            logits.height,
            fw,
            fh,
            cfg.threshold_logit,
        )
        .map_err(|source| SegmentRunError::Logits {
            frame: path.clone(),
            source,
        })?;
        output.write(name, |w| {
            write_mask(w, &mask).map_err(|e| std::io::Error::other(e.to_string()))
        })?;
        progress(i as u64 + 1, paths.len() as u64);
    }
    let run = ModelRun {
        stage: "segment",
        model: model_path,
        device: session.device.name(),
        onnxruntime: model.model().runtime().version.clone(),
        frames: paths.len() as u64,
        runs: paths.len() as u64,
        input_size: (mw, mh),
        model_s,
        model_kind: None,
    };
    Ok(commit_model_run(output, run, None, None)?)
}
