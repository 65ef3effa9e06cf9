//! Finding and checking the ONNX Runtime shared library before `ort` touches it (`ort` panics
//! on a missing or foreign library; atoll returns a typed error instead).

use super::InferError;
use std::ffi::CStr;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The ONNX Runtime minor version the pinned `ort` release speaks (its C API version).
pub const ORT_MINOR_VERSION: u32 = ort::MINOR_VERSION;
/// The PyPI `onnxruntime` release atoll is tested with, for the install hint.
pub const PIP_ONNXRUNTIME_VERSION: &str = "1.22.1";

/// Where the library was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LibrarySource {
    /// The `ORT_DYLIB_PATH` environment variable.
    Environment,
    /// The `capi/` folder of the Python `onnxruntime` package found by `python3`.
    Python,
}

/// The platform's library file name prefix and what follows it.
fn is_runtime_file_name(name: &str) -> bool {
    if name.contains("providers") {
        return false;
    }
    if cfg!(target_os = "windows") {
        name.eq_ignore_ascii_case("onnxruntime.dll")
    } else if cfg!(target_os = "macos") {
        name.starts_with("libonnxruntime") && name.ends_with(".dylib")
    } else {
        name.starts_with("libonnxruntime.so")
    }
}

/// Locates the ONNX Runtime library: `ORT_DYLIB_PATH` when set (it must name an existing file),
/// else the `capi/` folder of the Python `onnxruntime` package that `python3` imports.
///
/// ```
/// use atoll::infer::{find_library, InferError};
/// // With ORT_DYLIB_PATH naming a missing file, the error says what to do.
/// # if std::env::var_os("ORT_DYLIB_PATH").is_some() { return; }
/// std::env::set_var("ORT_DYLIB_PATH", "/no/such/libonnxruntime.so");
/// let e = find_library().unwrap_err();
/// std::env::remove_var("ORT_DYLIB_PATH");
/// assert!(matches!(e, InferError::DylibMissing { .. }));
/// assert!(e.to_string().contains("pip install onnxruntime=="));
/// ```
pub fn find_library() -> Result<(PathBuf, LibrarySource), InferError> {
    if let Some(p) = std::env::var_os("ORT_DYLIB_PATH").filter(|p| !p.is_empty()) {
        let path = PathBuf::from(p);
        if path.is_file() {
            return Ok((path, LibrarySource::Environment));
        }
        return Err(InferError::DylibMissing { path });
    }
    python_library()
        .map(|p| (p, LibrarySource::Python))
        .ok_or(InferError::RuntimeNotFound)
}

/// The library inside the Python `onnxruntime` package, when `python3` can import it.
fn python_library() -> Option<PathBuf> {
    let out = Command::new("python3")
        .args([
            "-c",
            "import os, onnxruntime; print(os.path.dirname(os.path.abspath(onnxruntime.__file__)))",
        ])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()).join("capi");
    let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(is_runtime_file_name)
        })
        .collect();
    found.sort();
    found.pop()
}

/// Opens the library and checks that it is ONNX Runtime of a usable version, without `ort`.
/// Returns the version string.
pub(super) fn check_library(path: &Path) -> Result<String, InferError> {
    // SAFETY: loading a shared library runs its initialisers; the user named this file (or it
    // is the Python package's own runtime) as ONNX Runtime, which is what it is checked to be.
    let lib = unsafe { libloading::Library::new(path) }.map_err(|e| InferError::NotALibrary {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    type GetApiBase = unsafe extern "system" fn() -> *const ort::sys::OrtApiBase;
    // SAFETY: `OrtGetApiBase` has this signature in every ONNX Runtime release.
    let getter = unsafe { lib.get::<GetApiBase>(b"OrtGetApiBase\0") }.map_err(|_| {
        InferError::NotOnnxRuntime {
            path: path.to_path_buf(),
        }
    })?;
    // SAFETY: the entry point takes no arguments and returns a pointer to a static table.
    let base = unsafe { getter() };
    if base.is_null() {
        return Err(InferError::NotOnnxRuntime {
            path: path.to_path_buf(),
        });
    }
    // SAFETY: `base` is non-null and points at the library's static OrtApiBase.
    let version = unsafe {
        let s = ((*base).GetVersionString)();
        if s.is_null() {
            String::new()
        } else {
            CStr::from_ptr(s).to_string_lossy().into_owned()
        }
    };
    let minor = version
        .split('.')
        .nth(1)
        .and_then(|m| m.parse::<u32>().ok())
        .unwrap_or(0);
    if !version.starts_with("1.") || minor < ORT_MINOR_VERSION {
        return Err(InferError::TooOld {
            path: path.to_path_buf(),
            version,
        });
    }
    // SAFETY: as above; GetApi returns null for an unsupported API version.
    let api = unsafe { ((*base).GetApi)(ort::sys::ORT_API_VERSION) };
    if api.is_null() {
        return Err(InferError::TooOld {
            path: path.to_path_buf(),
            version,
        });
    }
    // Keep the library loaded: `ort` opens it again and both handles share one mapping.
    std::mem::forget(lib);
    Ok(version)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn library_names() {
        if cfg!(target_os = "linux") {
            assert!(is_runtime_file_name("libonnxruntime.so.1.22.1"));
            assert!(is_runtime_file_name("libonnxruntime.so"));
            assert!(!is_runtime_file_name("libonnxruntime_providers_shared.so"));
            assert!(!is_runtime_file_name("libonnxruntime_providers_cuda.so"));
            assert!(!is_runtime_file_name("onnxruntime_pybind11_state.so"));
        }
    }

    #[test]
    fn files_that_are_not_onnx_runtime_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let fake = dir.path().join("libonnxruntime.so");
        std::fs::write(&fake, b"text, not ELF").unwrap();
        let e = check_library(&fake).unwrap_err();
        assert!(matches!(e, InferError::NotALibrary { .. }), "{e}");
        assert!(e.to_string().contains("ORT_DYLIB_PATH must name"), "{e}");
        let e = check_library(&dir.path().join("missing.so")).unwrap_err();
        assert!(matches!(e, InferError::NotALibrary { .. }), "{e}");
        if Path::new("/lib/x86_64-linux-gnu/libm.so.6").is_file() {
            let e = check_library(Path::new("/lib/x86_64-linux-gnu/libm.so.6")).unwrap_err();
            assert!(matches!(e, InferError::NotOnnxRuntime { .. }), "{e}");
        }
    }

    #[test]
    fn panics_become_messages() {
        let r: Result<(), String> = crate::infer::guarded(|| panic!("bad library at {}", 7));
        assert_eq!(r.unwrap_err(), "bad library at 7");
        assert_eq!(crate::infer::guarded(|| 5), Ok(5));
    }
}
