//! Which output folders atoll may replace: its own (recognised by the record it writes into
//! every output set), empty or missing ones, and those the user allowed; never one that is, or
//! lies inside or around, an input.

use super::{
    lock::INSIDE_LOCK, lock::LOCK_PREFIX, registry, OutputError, OutputRefusal, STAGING_PREFIX,
};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Record files by which atoll recognises a folder it wrote, with a key each must hold.
const RECORDS: [(&str, &str); 4] = [
    ("report.json", "atoll_version"),
    ("comparison.json", "atoll_version"),
    ("atlas.json", "atoll_version"),
    ("inference.json", "onnxruntime"),
];

/// Entries shown in a refusal.
const SHOWN: usize = 4;

/// Which output folders a writer may replace: said by its caller, for the folder it writes.
///
/// ```
/// use atoll::io::output::{check_replaceable, ReplacePolicy};
/// let tmp = tempfile::tempdir().unwrap();
/// std::fs::write(tmp.path().join("notes.txt"), "mine").unwrap();
/// assert!(check_replaceable(tmp.path(), ReplacePolicy::AtollOnly).is_err());
/// assert!(check_replaceable(tmp.path(), ReplacePolicy::Any).is_ok());
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ReplacePolicy {
    /// Only a missing or empty folder, or one atoll wrote (the default).
    #[default]
    AtollOnly,
    /// Any folder, also one of someone else's files (the user asked for it): its whole content
    /// is replaced by the new set. Never a file, nor an input.
    Any,
}

/// Checks that `dir` may receive a new output set: it is missing, an empty folder, a folder atoll
/// wrote (it holds atoll's `report.json`, `comparison.json`, `atlas.json` or `inference.json`,
/// or this process made it), or any folder with [`ReplacePolicy::Any`]. A file there, or a
/// folder of someone else's files, is refused with [`OutputRefusal::NotAFolder`] or
/// [`OutputRefusal::NotAtollFolder`].
pub fn check_replaceable(dir: &Path, policy: ReplacePolicy) -> Result<(), OutputError> {
    let meta = match fs::metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(OutputError::new(dir, e)),
    };
    if !meta.is_dir() {
        return Err(OutputError::refused(dir, OutputRefusal::NotAFolder));
    }
    if policy == ReplacePolicy::Any || registry::is_fresh(dir) {
        return Ok(());
    }
    let mut foreign: Vec<String> = Vec::new();
    for entry in fs::read_dir(dir).map_err(|e| OutputError::new(dir, e))? {
        let entry = entry.map_err(|e| OutputError::new(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with(STAGING_PREFIX) || name.starts_with(LOCK_PREFIX) || name == INSIDE_LOCK
        {
            continue;
        }
        if let Some((_, key)) = RECORDS.iter().find(|(file, _)| *file == name) {
            if holds_key(&entry.path(), key) {
                return Ok(());
            }
        }
        if !registry::is_fresh(&entry.path()) {
            foreign.push(name);
        }
    }
    if foreign.is_empty() {
        return Ok(());
    }
    foreign.sort();
    let count = foreign.len();
    foreign.truncate(SHOWN);
    Err(OutputError::refused(
        dir,
        OutputRefusal::NotAtollFolder {
            entries: foreign,
            count,
        },
    ))
}

/// Whether `path` is a JSON object with `key` at its top level.
fn holds_key(path: &Path, key: &str) -> bool {
    let Ok(text) = fs::read_to_string(path) else {
        return false;
    };
    serde_json::from_str::<serde_json::Value>(text.trim_start_matches('\u{feff}'))
        .ok()
        .and_then(|v| v.as_object().map(|o| o.contains_key(key)))
        .unwrap_or(false)
}

/// Checks that the output folder `out` is neither one of the `inputs` (files or folders the
/// run reads), nor inside one, nor around one (replacing it would remove the input), then that
/// it may be replaced under `policy` ([`check_replaceable`]). Paths are compared after
/// resolving symbolic links and `..`, so another spelling of an input is caught too.
pub fn check_output_folder(
    out: &Path,
    inputs: &[&Path],
    policy: ReplacePolicy,
) -> Result<(), OutputError> {
    let resolved_out = resolve(out);
    for input in inputs {
        let resolved = resolve(input);
        if resolved_out.starts_with(&resolved) || resolved.starts_with(&resolved_out) {
            return Err(OutputError::refused(
                out,
                OutputRefusal::OverlapsInput {
                    input: input.to_path_buf(),
                },
            ));
        }
    }
    check_replaceable(out, policy)
}

/// `path` made absolute with its longest existing ancestor canonicalised (links and `..`
/// resolved) and the rest appended.
fn resolve(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut existing = absolute.as_path();
    let mut rest: Vec<&std::ffi::OsStr> = Vec::new();
    loop {
        if let Ok(c) = existing.canonicalize() {
            let mut out = c;
            out.extend(rest.iter().rev());
            return out;
        }
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name);
                existing = parent;
            }
            _ => return absolute,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn foreign_folders_are_refused_and_atoll_folders_accepted() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        check_replaceable(&out, ReplacePolicy::AtollOnly).unwrap();
        fs::create_dir(&out).unwrap();
        check_replaceable(&out, ReplacePolicy::AtollOnly).unwrap();
        fs::write(out.join("notes.txt"), "mine").unwrap();
        let err = check_replaceable(&out, ReplacePolicy::AtollOnly).unwrap_err();
        assert!(matches!(
            err.refusal(),
            Some(OutputRefusal::NotAtollFolder { count: 1, .. })
        ));
        assert!(super::super::tests::chain(&err).contains("notes.txt"));
        fs::write(out.join("report.json"), r#"{"name": "x"}"#).unwrap();
        assert!(
            check_replaceable(&out, ReplacePolicy::AtollOnly).is_err(),
            "not atoll's report"
        );
        fs::write(out.join("report.json"), r#"{"atoll_version": "0.1.0"}"#).unwrap();
        check_replaceable(&out, ReplacePolicy::AtollOnly).unwrap();
        let file = tmp.path().join("file");
        fs::write(&file, "x").unwrap();
        let err = check_replaceable(&file, ReplacePolicy::AtollOnly).unwrap_err();
        assert!(matches!(err.refusal(), Some(OutputRefusal::NotAFolder)));
        let other = tmp.path().join("other");
        fs::create_dir(&other).unwrap();
        fs::write(other.join("a"), "a").unwrap();
        assert!(check_replaceable(&other, ReplacePolicy::AtollOnly).is_err());
        check_replaceable(&other, ReplacePolicy::Any).unwrap();
        // Not even `Any` replaces a file by a folder.
        let err = check_replaceable(&file, ReplacePolicy::Any).unwrap_err();
        assert!(matches!(err.refusal(), Some(OutputRefusal::NotAFolder)));
    }

    #[test]
    fn outputs_in_or_around_inputs_are_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let scene = tmp.path().join("scene");
        let masks = scene.join("masks");
        fs::create_dir_all(&masks).unwrap();
        for out in [
            masks.clone(),
            masks.join("sub/new"),
            masks.join("../masks"),
            scene.clone(),
            tmp.path().to_path_buf(),
        ] {
            let err = check_output_folder(&out, &[&masks], ReplacePolicy::AtollOnly).unwrap_err();
            assert!(
                matches!(err.refusal(), Some(OutputRefusal::OverlapsInput { .. })),
                "{}",
                out.display()
            );
        }
        check_output_folder(&scene.join("out"), &[&masks], ReplacePolicy::AtollOnly).unwrap();
        check_output_folder(
            &tmp.path().join("runs/a"),
            &[&masks],
            ReplacePolicy::AtollOnly,
        )
        .unwrap();
    }
}
