//! ONNX Runtime inference through `ort` (loaded at run time, `load-dynamic`): finding the
//! library, sessions on the CPU or the CUDA execution provider, and the two model signatures
//! atoll runs — a Pi3-style or VGGT reconstructor ([`Pi3Model`], [`VggtModel`], either as a
//! [`Reconstructor`] told apart by its outputs), a binary segmenter
//! ([`Segmenter`]) and a promptable SAM-family encoder and decoder ([`PromptedSegmenter`]). This is the only module that uses `ort`; `docs/inference.md` documents the
//! signatures and how to export models.
//!
//! The runtime is found through `ORT_DYLIB_PATH`, else the Python `onnxruntime` package
//! (`python3 -m pip install onnxruntime==1.22.1`); it is checked before `ort` loads it, so a
//! missing or wrong library is an [`InferError`], never a panic.

use crate::setting::{check, ConfigError, Setting};
use std::path::PathBuf;
use std::sync::OnceLock;

mod kind;
mod library;
mod pi3;
mod sam;
mod segmenter;
mod session;
mod vggt;

pub use kind::{detect_kinds, ChunkOutput, ModelKind, Reconstructor};
pub use library::{find_library, LibrarySource, ORT_MINOR_VERSION, PIP_ONNXRUNTIME_VERSION};
pub use pi3::{Pi3Model, PI3_OUTPUTS};
pub use sam::{Candidates, Embeddings, PromptedSegmenter};
pub use segmenter::{Segmenter, SegmenterLogits};
pub use session::{InputValues, Model, NamedInput, OutputTensor, TensorInfo};
pub use vggt::{VggtModel, VGGT_DEPTH_OUTPUTS, VGGT_POINT_OUTPUTS, VGGT_POSE_OUTPUT};

/// Why inference could not run. Each message says what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InferError {
    /// No library found.
    #[error(
        "ONNX Runtime not found: install it with `python3 -m pip install onnxruntime=={ver}` \
         (atoll finds the Python package), or set ORT_DYLIB_PATH=/path/to/libonnxruntime.so \
         (ONNX Runtime 1.{minor} or newer)",
        ver = PIP_ONNXRUNTIME_VERSION,
        minor = ORT_MINOR_VERSION
    )]
    RuntimeNotFound,
    /// `ORT_DYLIB_PATH` names no file.
    #[error(
        "ORT_DYLIB_PATH={}: no such file; point it at libonnxruntime.so (ONNX Runtime 1.{minor} \
         or newer), or unset it after `python3 -m pip install onnxruntime=={ver}`",
        path.display(),
        ver = PIP_ONNXRUNTIME_VERSION,
        minor = ORT_MINOR_VERSION
    )]
    DylibMissing {
        /// The path given.
        path: PathBuf,
    },
    /// The file is not a loadable shared library.
    #[error(
        "{}: not a loadable shared library ({reason}); ORT_DYLIB_PATH must name \
         libonnxruntime.so itself",
        path.display()
    )]
    NotALibrary {
        /// The library path.
        path: PathBuf,
        /// The loader's message.
        reason: String,
    },
    /// A library, but not ONNX Runtime.
    #[error("{}: a shared library without OrtGetApiBase, so not ONNX Runtime", path.display())]
    NotOnnxRuntime {
        /// The library path.
        path: PathBuf,
    },
    /// ONNX Runtime older than the pinned API.
    #[error(
        "{}: ONNX Runtime {version} is too old; atoll needs 1.{minor} or newer \
         (`python3 -m pip install onnxruntime=={ver}`)",
        path.display(),
        minor = ORT_MINOR_VERSION,
        ver = PIP_ONNXRUNTIME_VERSION
    )]
    TooOld {
        /// The library path.
        path: PathBuf,
        /// Its version string.
        version: String,
    },
    /// `ort` could not set up its environment.
    #[error("{}: ONNX Runtime failed to start: {reason}", path.display())]
    InitFailed {
        /// The library path.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// `--device cuda` with a CPU-only library, or CUDA failed to start.
    #[error(
        "the CUDA execution provider is not available in {} ({reason}); install the GPU build \
         (`python3 -m pip install onnxruntime-gpu=={ver}` with CUDA 12 and cuDNN 9) or run \
         on the CPU",
        path.display(),
        ver = PIP_ONNXRUNTIME_VERSION
    )]
    NoCuda {
        /// The library path.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
    /// The model file could not be loaded.
    #[error("{}: cannot load the ONNX model: {reason}", path.display())]
    ModelLoad {
        /// The model path.
        path: PathBuf,
        /// ONNX Runtime's message.
        reason: String,
    },
    /// The model's inputs or outputs do not match the signature atoll runs.
    #[error("{}: {problem} (see docs/inference.md for the accepted signatures)", path.display())]
    Signature {
        /// The model path.
        path: PathBuf,
        /// What does not match.
        problem: String,
    },
    /// Running the model failed.
    #[error("{}: inference failed: {reason}", path.display())]
    Run {
        /// The model path.
        path: PathBuf,
        /// ONNX Runtime's message.
        reason: String,
    },
}

/// Where the model runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Device {
    /// ONNX Runtime's CPU execution provider.
    #[default]
    Cpu,
    /// The CUDA execution provider (GPU 0); an error when the library lacks it.
    Cuda,
}

impl Device {
    /// `cpu` or `cuda`.
    pub fn name(self) -> &'static str {
        match self {
            Device::Cpu => "cpu",
            Device::Cuda => "cuda",
        }
    }
}

/// The runtime in use.
#[derive(Debug, Clone, PartialEq)]
pub struct RuntimeInfo {
    /// The library file.
    pub path: PathBuf,
    /// How it was found.
    pub source: LibrarySource,
    /// Its version string, e.g. `1.22.1`.
    pub version: String,
}

/// Session settings.
///
/// ```
/// use atoll::infer::{Device, SessionConfig};
/// assert_eq!(SessionConfig::default().device, Device::Cpu);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SessionConfig {
    /// Execution provider.
    pub device: Device,
    /// Intra-op threads (None: ONNX Runtime's default, one per core).
    pub threads: Option<usize>,
}

impl SessionConfig {
    /// Checks the thread count (at least 1 when given).
    ///
    /// ```
    /// use atoll::infer::{Device, SessionConfig};
    /// let cfg = SessionConfig { device: Device::Cpu, threads: Some(0) };
    /// assert_eq!(cfg.validate().unwrap_err().to_string(), "session.threads must be at least 1, got 0");
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self.threads {
            Some(n) => check(Setting::Threads, n >= 1, "at least 1", n),
            None => Ok(()),
        }
    }
}

static RUNTIME: OnceLock<Result<RuntimeInfo, InferError>> = OnceLock::new();

/// Finds, checks and starts ONNX Runtime once per process; later calls return the same result.
///
/// ```no_run
/// let rt = atoll::infer::init_runtime().unwrap();
/// println!("ONNX Runtime {} from {}", rt.version, rt.path.display());
/// ```
pub fn init_runtime() -> Result<RuntimeInfo, InferError> {
    RUNTIME.get_or_init(start_runtime).clone()
}

fn start_runtime() -> Result<RuntimeInfo, InferError> {
    let (path, source) = find_library()?;
    let version = library::check_library(&path)?;
    let path_text = path.to_string_lossy().into_owned();
    let committed = guarded(|| ort::init_from(path_text).with_name("atoll").commit());
    match committed {
        Ok(Ok(_)) => Ok(RuntimeInfo {
            path,
            source,
            version,
        }),
        Ok(Err(e)) => Err(InferError::InitFailed {
            path,
            reason: e.to_string(),
        }),
        Err(reason) => Err(InferError::InitFailed { path, reason }),
    }
}

/// Runs `f`, turning a panic inside `ort` into an error message (without printing it).
pub(crate) fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    result.map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_string()))
            .unwrap_or_else(|| "ONNX Runtime panicked".to_string())
    })
}
