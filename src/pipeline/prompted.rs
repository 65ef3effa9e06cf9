//! `atoll segment --encoder ENC.onnx --decoder DEC.onnx` as one library call: a SAM-family
//! encoder run once per frame, its decoder prompted with a positive point at the projection of
//! the orbit's point of interest, the best-scored mask per frame written as today's masks, and
//! `inference.json` with the family, each frame's prompt and score.

use super::segment::{mask_names, SegmentRunError};
use crate::infer::{InferError, PromptedSegmenter, SessionConfig};
use crate::io::frames::{frames_size, list_frames, read_frame, FrameError};
use crate::io::ges::read_tracking_file;
use crate::io::masks::write_mask;
use crate::io::output::{OutputError, StagedOutput};
use crate::io::report::{InferenceRecord, PromptedFrame, PromptedRecord};
use crate::io::shown::shown_path;
use crate::io::InputError;
use crate::method::geodesy::LocalFrame;
use crate::method::prompt::PromptError;
use crate::method::prompt::{best_candidate, frame_prompts, grid_to_mask, GridCover, PromptConfig};
use crate::pipeline::{commit_model_run, ModelRun};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The graphs and the orbit of a promptable segmentation run.
#[derive(Debug, Clone, PartialEq)]
pub struct PromptedModels<'a> {
    /// The image encoder graph.
    pub encoder: &'a Path,
    /// The mask decoder graph.
    pub decoder: &'a Path,
    /// The GES tracking JSON of the frames (frame i is tracked frame i).
    pub tracking: &'a Path,
}

/// Why a promptable segmentation run failed.
#[derive(Debug, thiserror::Error)]
pub enum PromptedRunError {
    /// A setting is out of range.
    #[error(transparent)]
    Config(#[from] crate::setting::ConfigError),
    /// A frame could not be listed or read (the error names it).
    #[error(transparent)]
    Frames(#[from] FrameError),
    /// Frame names clash.
    #[error(transparent)]
    Names(Box<SegmentRunError>),
    /// The tracking could not be read.
    #[error(transparent)]
    Tracking(Box<InputError>),
    /// The frames and the tracking disagree on the frame count.
    #[error(
        "{}: {tracked} tracked frames, but {frames} frames in {}; give the tracking of these \
         frames (frame i must be tracked frame i)",
        tracking.display(),
        folder.display()
    )]
    FrameCount {
        /// The tracking file.
        tracking: PathBuf,
        /// Frames in it.
        tracked: usize,
        /// The frames folder.
        folder: PathBuf,
        /// Frames there.
        frames: usize,
    },
    /// No prompt can be placed.
    #[error("{}: {source}", tracking.display())]
    Prompt {
        /// The tracking file.
        tracking: PathBuf,
        /// Why.
        #[source]
        source: PromptError,
    },
    /// The models could not be loaded or run.
    #[error(transparent)]
    Infer(#[from] InferError),
    /// The decoder gave no usable mask for a frame.
    #[error(
        "{}: the decoder gave no finite score or a mask grid of the wrong size; check that \
         the decoder belongs to the encoder",
        frame.display()
    )]
    NoMask {
        /// The frame.
        frame: PathBuf,
    },
    /// The mask folder could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl From<SegmentRunError> for PromptedRunError {
    fn from(e: SegmentRunError) -> Self {
        PromptedRunError::Names(Box::new(e))
    }
}

impl From<InputError> for PromptedRunError {
    fn from(e: InputError) -> Self {
        PromptedRunError::Tracking(Box::new(e))
    }
}

/// Segments every frame of `frames` with the SAM-family pair of `models` into mask PNGs in
/// `out` (one per frame, at the frame's size, named after it; all land together or none);
/// returns the inference record also written there as `inference.json`. Frames whose best
/// score is below `cfg.min_score` are flagged there and warned about. `progress` gets (frames
/// done, frames in all).
pub fn segment_prompted_folder(
    frames: &Path,
    models: &PromptedModels<'_>,
    out: &Path,
    cfg: &PromptConfig,
    session: &SessionConfig,
    progress: &dyn Fn(u64, u64),
) -> Result<InferenceRecord, PromptedRunError> {
    cfg.validate()?;
    session.validate()?;
    let paths = list_frames(frames)?;
    let (fw, fh) = frames_size(&paths)?;
    let names = mask_names(&paths)?;
    let tracking = read_tracking_file(models.tracking)?;
    if tracking.frames.len() != paths.len() {
        return Err(PromptedRunError::FrameCount {
            tracking: models.tracking.to_path_buf(),
            tracked: tracking.frames.len(),
            folder: frames.to_path_buf(),
            frames: paths.len(),
        });
    }
    let cameras = tracking.cameras_enu(&LocalFrame::new(tracking.centroid_origin()));
    // Sea level is z = 0 in the ENU frame of an origin at height 0.
    let (poi, prompts) =
        frame_prompts(&cameras, 0.0, fw, fh, cfg).map_err(|source| PromptedRunError::Prompt {
            tracking: models.tracking.to_path_buf(),
            source,
        })?;
    let mut model = PromptedSegmenter::load(models.encoder, models.decoder, session)?;
    let detected = model.detected().clone();
    let letterbox = detected.image_spec(fw, fh).letterbox;
    log::info!(
        "{} frames of {fw}×{fh}: {} encoder and decoder, prompted at the point of interest \
         (ENU {:.1} m, {:.1} m)",
        paths.len(),
        detected.family.name(),
        poi[0],
        poi[1]
    );
    let mut output = StagedOutput::create(out)?;
    let mut model_s = 0.0;
    let mut records = Vec::with_capacity(paths.len());
    progress(0, paths.len() as u64);
    for (i, ((path, name), prompt)) in paths.iter().zip(&names).zip(&prompts).enumerate() {
        let img = read_frame(path)?;
        let (points, labels) = prompt.points();
        let start = Instant::now();
        let emb = model.encode(&img)?;
        let cands = model.decode(&emb, &points, &labels)?;
        model_s += start.elapsed().as_secs_f64();
        let no_mask = || PromptedRunError::NoMask {
            frame: path.clone(),
        };
        let (k, score) = best_candidate(&cands.scores).ok_or_else(no_mask)?;
        let cover = if (cands.width, cands.height) == (fw as usize, fh as usize) {
            GridCover::Frame
        } else {
            GridCover::Input
        };
        let mask = grid_to_mask(
            cands.grid(k),
            cands.width,
            cands.height,
            cover,
            &letterbox,
            cfg.threshold_logit,
        )
        .ok_or_else(no_mask)?;
        output.write(name, |w| {
            write_mask(w, &mask).map_err(|e| std::io::Error::other(e.to_string()))
        })?;
        records.push(PromptedFrame {
            frame: path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            prompt_px: prompt.positive,
            negatives: prompt.negatives.len(),
            candidate: k,
            score,
            low_score: score < cfg.min_score,
            island_px: mask.bits().iter().filter(|b| **b).count() as u64,
        });
        progress(i as u64 + 1, paths.len() as u64);
    }
    let low: Vec<&str> = records
        .iter()
        .filter(|r| r.low_score)
        .map(|r| r.frame.as_str())
        .collect();
    if !low.is_empty() {
        let shown: Vec<&str> = low.iter().take(5).copied().collect();
        log::warn!(
            "{} of {} frames scored below {} (e.g. {}): the prompt at the orbit's point of \
             interest may have missed the island there; see inference.json",
            low.len(),
            records.len(),
            cfg.min_score,
            shown.join(", ")
        );
    }
    let prompted = PromptedRecord {
        family: detected.family.name().to_string(),
        encoder: shown_path(models.encoder, None),
        decoder: shown_path(models.decoder, None),
        point_of_interest_enu_m: poi,
        min_score: cfg.min_score,
        low_score_frames: low.len() as u64,
        frames: records,
    };
    let run = ModelRun {
        stage: "segment",
        model: models.encoder,
        device: session.device.name(),
        onnxruntime: model.encoder().runtime().version.clone(),
        frames: paths.len() as u64,
        runs: paths.len() as u64,
        input_size: (letterbox.input.0 as usize, letterbox.input.1 as usize),
        model_s,
        model_kind: None,
    };
    Ok(commit_model_run(output, run, None, Some(prompted))?)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_error_stays_small() {
        assert!(std::mem::size_of::<super::PromptedRunError>() < 128);
    }
}
