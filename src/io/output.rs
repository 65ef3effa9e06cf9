//! Atomic output: a run's products form one set that replaces the output folder's previous
//! content in one step, or not at all.
//!
//! [`StagedOutput::create`] builds the new set in a hidden sibling of the output folder
//! (`.atoll-partial-NAME-PID`) and, at [`StagedOutput::commit`], swaps the two folders with one
//! atomic rename (Linux `renameat2(RENAME_EXCHANGE)`; elsewhere, or on file systems without it,
//! two renames, see docs/robustness.md), then removes the old set. Products of an earlier run
//! that this run did not write do not survive, and a crash never leaves a mix of both sets.
//! [`StagedOutput::update`] adds files to a folder instead (a comparison beside a run's
//! report, an atlas's summary files), each renamed into place after all were written.
//!
//! Every writer first takes the folder's [`OutputLock`] (a `flock`ed file beside it): a second
//! writer is refused, and the partial folders a killed writer left are removed by the next
//! holder of the lock (never while their writer still runs, whatever its process id). A folder
//! holding files atoll did not write is refused unless the caller's [`ReplacePolicy`] allows
//! replacing it ([`check_output_folder`], [`StagedOutput::create_with`]). On SIGINT and SIGTERM the partial folders
//! are removed ([`install_signal_cleanup`]). A single file is written atomically by
//! [`write_file_atomic`]; a whole folder tree by [`StagedFolder`].

mod lock;
mod policy;
mod registry;

pub use lock::{remove_stale_locks, OutputLock, INSIDE_LOCK, LOCK_PREFIX};
pub use policy::{check_output_folder, check_replaceable, ReplacePolicy};
pub use registry::install_signal_cleanup;

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Name prefix of partial (staging) folders: `.atoll-partial-NAME-PID` beside a folder being
/// replaced, `.atoll-partial-PID` inside a folder being added to.
pub const STAGING_PREFIX: &str = ".atoll-partial-";
/// Name prefix of the previous set while it is being swapped out (only without an atomic
/// exchange): `.atoll-old-NAME-PID`.
pub const BACKUP_PREFIX: &str = ".atoll-old-";

/// Could not write an output.
#[derive(Debug, thiserror::Error)]
#[error("{}", path.display())]
pub struct OutputError {
    /// The file or folder.
    pub path: PathBuf,
    /// Why: an I/O error, or an [`OutputRefusal`] inside one (see [`OutputError::refusal`]).
    #[source]
    pub source: io::Error,
}

/// Why atoll refuses to write an output folder.
#[derive(Debug, thiserror::Error)]
pub enum OutputRefusal {
    /// Another writer holds the folder's lock.
    #[error(
        "another atoll process is writing this output (it holds the lock {}); wait for it to \
         finish, or write somewhere else",
        lock.display()
    )]
    Busy {
        /// The lock file.
        lock: PathBuf,
    },
    /// The folder holds files that are not atoll's.
    #[error(
        "this folder holds {count} entr{} atoll did not write ({}{}); choose a new or empty \
         folder, or allow replacing this one (all of its content would be replaced)",
        if *count == 1 { "y" } else { "ies" },
        entries.join(", "),
        if *count > entries.len() { ", ..." } else { "" }
    )]
    NotAtollFolder {
        /// The first few entries, by name.
        entries: Vec<String>,
        /// How many there are.
        count: usize,
    },
    /// A file is where the output folder should be.
    #[error("this is a file, not a folder; give a folder path for the output")]
    NotAFolder,
    /// The output path is a symbolic link: replacing it would replace the link, not the folder
    /// it points to.
    #[error(
        "this is a symbolic link (to {}); give the folder itself, or a new path",
        to.display()
    )]
    SymbolicLink {
        /// Where the link points.
        to: PathBuf,
    },
    /// The output folder is an input, inside one, or around one.
    #[error(
        "the output folder is, lies inside or contains the input {}; write the output \
         somewhere else so that the inputs stay intact",
        input.display()
    )]
    OverlapsInput {
        /// The input as given.
        input: PathBuf,
    },
}

impl OutputError {
    fn new(path: &Path, source: io::Error) -> OutputError {
        OutputError {
            path: path.to_path_buf(),
            source,
        }
    }

    fn refused(path: &Path, refusal: OutputRefusal) -> OutputError {
        let kind = match refusal {
            OutputRefusal::Busy { .. } => io::ErrorKind::ResourceBusy,
            OutputRefusal::NotAtollFolder { .. } => io::ErrorKind::AlreadyExists,
            OutputRefusal::NotAFolder => io::ErrorKind::NotADirectory,
            OutputRefusal::OverlapsInput { .. } | OutputRefusal::SymbolicLink { .. } => {
                io::ErrorKind::InvalidInput
            }
        };
        OutputError::new(path, io::Error::new(kind, refusal))
    }

    /// The refusal, when atoll refused to write rather than the system failing.
    pub fn refusal(&self) -> Option<&OutputRefusal> {
        self.source.get_ref()?.downcast_ref()
    }
}

/// A set of files being written into `dir`.
///
/// ```
/// use atoll::io::output::StagedOutput;
/// use std::io::Write;
/// let dir = tempfile::tempdir().unwrap();
/// let out = dir.path().join("run");
/// std::fs::create_dir(&out).unwrap();
/// let mut staged = StagedOutput::create(&out).unwrap();
/// staged.write("report.json", |w| w.write_all(b"{}")).unwrap();
/// assert!(!out.join("report.json").exists()); // staged, not yet in place
/// staged.commit().unwrap();
/// assert_eq!(std::fs::read(out.join("report.json")).unwrap(), b"{}");
/// ```
#[derive(Debug)]
pub struct StagedOutput {
    dir: PathBuf,
    staging: PathBuf,
    files: Vec<String>,
    mode: Mode,
    /// Which folders may have their files replaced.
    policy: ReplacePolicy,
    committed: bool,
}

#[derive(Debug)]
enum Mode {
    /// The whole folder is replaced by the staged one.
    Replace(StagedFolder),
    /// Files are added to the folder; the lock when this output holds it.
    Update(Option<OutputLock>),
}

impl StagedOutput {
    /// Starts a new set of files that will replace `dir` and all its content at
    /// [`StagedOutput::commit`]. Takes the folder's lock, refuses a folder holding files atoll
    /// did not write ([`check_replaceable`]) and creates the partial folder beside `dir`, so an
    /// unwritable or busy output fails fast: call it before long work. Partial folders of
    /// earlier, killed writers are removed. Folders that this process committed inside `dir`
    /// before (a run's `reconstruction/` made from its frames) are carried into the new set.
    pub fn create(dir: &Path) -> Result<StagedOutput, OutputError> {
        StagedOutput::create_with(dir, ReplacePolicy::default())
    }

    /// As [`StagedOutput::create`], replacing the folders that `policy` allows.
    pub fn create_with(dir: &Path, policy: ReplacePolicy) -> Result<StagedOutput, OutputError> {
        let folder = StagedFolder::create_checked(dir, Some(policy))?;
        Ok(StagedOutput {
            dir: dir.to_path_buf(),
            staging: folder.path().to_path_buf(),
            files: Vec::new(),
            mode: Mode::Replace(folder),
            policy,
            committed: false,
        })
    }

    /// Starts files to be added to `dir` (created when missing), replacing only files of the
    /// same names: staged in `dir/.atoll-partial-PID`, renamed one by one at commit. Takes the
    /// folder's inner lock ([`OutputLock::acquire_inside`]). The commit refuses to replace an
    /// existing file of the same name in a folder atoll did not write ([`check_replaceable`]).
    pub fn update(dir: &Path) -> Result<StagedOutput, OutputError> {
        StagedOutput::update_with(dir, ReplacePolicy::default())
    }

    /// As [`StagedOutput::update`], replacing files in the folders that `policy` allows.
    pub fn update_with(dir: &Path, policy: ReplacePolicy) -> Result<StagedOutput, OutputError> {
        let lock = OutputLock::acquire_inside(dir)?;
        StagedOutput::update_inner(dir, Some(lock), policy)
    }

    /// As [`StagedOutput::update`], under a lock of `dir` the caller already holds (an atlas
    /// folder, locked for the whole run).
    pub fn update_locked(lock: &OutputLock) -> Result<StagedOutput, OutputError> {
        StagedOutput::update_inner(lock.target(), None, ReplacePolicy::default())
    }

    fn update_inner(
        dir: &Path,
        lock: Option<OutputLock>,
        policy: ReplacePolicy,
    ) -> Result<StagedOutput, OutputError> {
        fs::create_dir_all(dir).map_err(|e| OutputError::new(dir, e))?;
        remove_inner_staging(dir);
        let staging = dir.join(format!("{STAGING_PREFIX}{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| OutputError::new(&staging, e))?;
        }
        fs::create_dir(&staging).map_err(|e| OutputError::new(dir, e))?;
        registry::add_cleanup(&staging);
        Ok(StagedOutput {
            dir: dir.to_path_buf(),
            staging,
            files: Vec::new(),
            mode: Mode::Update(lock),
            policy,
            committed: false,
        })
    }

    /// The final folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes the file `name` through `write`, buffered. `name` is a file name or a relative
    /// path into subfolders (`pcd/combined_pcd.ply`), which are created as needed; a path that
    /// leaves the folder (`..`, absolute) is refused.
    pub fn write<F>(&mut self, name: &str, write: F) -> Result<(), OutputError>
    where
        F: FnOnce(&mut dyn Write) -> io::Result<()>,
    {
        let relative = Path::new(name);
        if name.is_empty()
            || !relative
                .components()
                .all(|c| matches!(c, std::path::Component::Normal(_)))
        {
            return Err(OutputError::new(
                &self.dir.join(name),
                io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "not a path inside the output folder",
                ),
            ));
        }
        let path = self.staging.join(name);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).map_err(|e| OutputError::new(&self.dir.join(name), e))?;
        }
        let file =
            fs::File::create(&path).map_err(|e| OutputError::new(&self.dir.join(name), e))?;
        let mut out = BufWriter::new(file);
        let written = write(&mut out)
            .and_then(|()| out.flush())
            .and_then(|()| out.get_ref().sync_all());
        if let Err(e) = written {
            // A half-written file must not become part of the set.
            drop(out);
            let _ = fs::remove_file(&path);
            return Err(OutputError::new(&self.dir.join(name), e));
        }
        self.files.push(name.to_string());
        Ok(())
    }

    /// Puts the written files in place and returns their final paths.
    ///
    /// From [`StagedOutput::create`]: the staged folder replaces the output folder in one
    /// rename (see the module doc). From [`StagedOutput::update`]: each file is renamed into
    /// the folder; before the first rename every target is checked (a folder where a file must
    /// land fails here, with nothing moved), and should a rename still fail, the files already
    /// moved are moved back (a previous product they replaced is lost).
    pub fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        let done: Vec<PathBuf> = self.files.iter().map(|n| self.dir.join(n)).collect();
        match std::mem::replace(&mut self.mode, Mode::Update(None)) {
            Mode::Replace(folder) => {
                self.committed = true;
                folder.commit()?;
            }
            Mode::Update(_lock) => {
                self.commit_files(&done)?;
                self.committed = true;
                sync_dir(&self.dir);
                registry::remove_cleanup(&self.staging);
                fs::remove_dir_all(&self.staging)
                    .map_err(|e| OutputError::new(&self.staging, e))?;
            }
        }
        Ok(done)
    }

    fn commit_files(&self, targets: &[PathBuf]) -> Result<(), OutputError> {
        for target in targets {
            if target.is_dir() {
                return Err(OutputError::new(
                    target,
                    io::Error::new(
                        io::ErrorKind::AlreadyExists,
                        "a folder is in the way of this product; move it and run again",
                    ),
                ));
            }
        }
        let existing: Vec<String> = self
            .files
            .iter()
            .zip(targets)
            .filter(|(_, t)| fs::symlink_metadata(t).is_ok())
            .map(|(n, _)| n.clone())
            .collect();
        if !existing.is_empty() && check_replaceable(&self.dir, self.policy).is_err() {
            let count = existing.len();
            return Err(OutputError::refused(
                &self.dir,
                OutputRefusal::NotAtollFolder {
                    entries: existing,
                    count,
                },
            ));
        }
        for (i, (name, target)) in self.files.iter().zip(targets).enumerate() {
            let moved = match target.parent() {
                Some(parent) => fs::create_dir_all(parent),
                None => Ok(()),
            }
            .and_then(|()| fs::rename(self.staging.join(name), target));
            if let Err(e) = moved {
                for (back, moved) in self.files.iter().zip(targets).take(i) {
                    let _ = fs::rename(moved, self.staging.join(back));
                }
                return Err(OutputError::new(target, e));
            }
        }
        Ok(())
    }
}

impl Drop for StagedOutput {
    fn drop(&mut self) {
        if !self.committed && matches!(self.mode, Mode::Update(_)) {
            let _ = fs::remove_dir_all(&self.staging);
            registry::remove_cleanup(&self.staging);
        }
    }
}

/// Writes the file at `path` atomically: into a temporary file in the same folder (flushed to
/// disk), renamed over `path` only once `write` succeeded. On any failure `path` is untouched and
/// the temporary file is removed.
///
/// ```
/// use atoll::io::output::write_file_atomic;
/// use std::io::Write;
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("orbit.esp");
/// write_file_atomic(&path, |w| w.write_all(b"{}")).unwrap();
/// let failed = write_file_atomic(&path, |_| Err(std::io::Error::other("disk full")));
/// assert!(failed.unwrap_err().to_string().contains("orbit.esp"));
/// assert_eq!(std::fs::read(&path).unwrap(), b"{}"); // the first version is intact
/// assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1); // no temporary left
/// ```
pub fn write_file_atomic<F>(path: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut dyn Write) -> io::Result<()>,
{
    let err = |e| OutputError::new(path, e);
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".atoll-tmp-")
        .tempfile_in(parent)
        .map_err(err)?;
    {
        let mut out = BufWriter::new(tmp.as_file_mut());
        write(&mut out).and_then(|()| out.flush()).map_err(err)?;
    }
    tmp.as_file().sync_all().map_err(err)?;
    // Dropped on failure, the temporary file is removed.
    tmp.persist(path).map_err(|e| err(e.error))?;
    sync_dir(parent);
    Ok(())
}

/// A whole folder written atomically: built under a hidden sibling `.atoll-partial-NAME-PID`,
/// then swapped into place by [`StagedFolder::commit`] (replacing a folder of that name).
/// Dropped without a commit, the partial folder is removed, so a failure leaves the target as
/// it was. The target's [`OutputLock`] is held from `create` to the end. For outputs made of
/// many files in subfolders (a synthetic scene, an atlas island).
///
/// ```
/// use atoll::io::output::StagedFolder;
/// let dir = tempfile::tempdir().unwrap();
/// let target = dir.path().join("scene");
/// let staged = StagedFolder::create(&target).unwrap();
/// std::fs::create_dir(staged.path().join("masks")).unwrap();
/// assert!(!target.exists()); // built aside
/// staged.commit().unwrap();
/// assert!(target.join("masks").is_dir());
/// ```
#[derive(Debug)]
pub struct StagedFolder {
    target: PathBuf,
    work: PathBuf,
    committed: bool,
    _lock: OutputLock,
}

impl StagedFolder {
    /// Takes the target's lock, removes partial folders that earlier (killed) writers of it
    /// left, and creates the empty partial folder beside `target` (its parent is created when
    /// missing). No check of what the target holds: the caller decides that it may go.
    pub fn create(target: &Path) -> Result<StagedFolder, OutputError> {
        StagedFolder::create_checked(target, None)
    }

    /// `check`: the policy under which the target's content may be replaced (`None`: no check).
    fn create_checked(
        target: &Path,
        check: Option<ReplacePolicy>,
    ) -> Result<StagedFolder, OutputError> {
        let err = |e| OutputError::new(target, e);
        if fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink()) {
            let to = fs::read_link(target).unwrap_or_default();
            return Err(OutputError::refused(
                target,
                OutputRefusal::SymbolicLink { to },
            ));
        }
        let lock = OutputLock::acquire(target)?;
        if let Some(policy) = check {
            check_replaceable(target, policy)?;
        } else if target.exists() && !target.is_dir() {
            return Err(OutputError::refused(target, OutputRefusal::NotAFolder));
        }
        if fs::metadata(target).is_ok_and(|m| m.permissions().readonly()) {
            // Swapping would work (the parent is what a rename changes), but a read-only folder
            // says it is not to be written.
            return Err(OutputError::new(
                target,
                io::Error::new(
                    io::ErrorKind::PermissionDenied,
                    "the folder is read-only; make it writable or write somewhere else",
                ),
            ));
        }
        remove_stale_siblings(target);
        let work = hidden_sibling(target, STAGING_PREFIX, &format!("-{}", std::process::id()))?;
        if work.exists() {
            fs::remove_dir_all(&work).map_err(|e| OutputError::new(&work, e))?;
        }
        fs::create_dir_all(&work).map_err(err)?;
        registry::add_cleanup(&work);
        Ok(StagedFolder {
            target: target.to_path_buf(),
            work,
            committed: false,
            _lock: lock,
        })
    }

    /// The partial folder to write into.
    pub fn path(&self) -> &Path {
        &self.work
    }

    /// Replaces the target by the partial folder in one step (see the module doc), then
    /// removes the previous content. Folders this process committed inside the old target
    /// come along into the new one, unless the new one has an entry of that name.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let backup = hidden_sibling(
            &self.target,
            BACKUP_PREFIX,
            &format!("-{}", std::process::id()),
        )?;
        let old = {
            // A signal arriving now waits for the swap to finish (see registry).
            let mut cleanup = registry::hold_cleanup();
            let carried = carry_fresh(&self.target, &self.work);
            let old = match swap_into_place(&self.work, &self.target, &backup) {
                Ok(old) => old,
                Err(e) => {
                    for name in carried {
                        let _ = fs::rename(self.work.join(&name), self.target.join(&name));
                    }
                    return Err(OutputError::new(&self.target, e));
                }
            };
            self.committed = true;
            if let Some(i) = cleanup.iter().rposition(|p| *p == self.work) {
                cleanup.remove(i);
            }
            if let Some(old) = &old {
                cleanup.push(old.clone());
            }
            old
        };
        registry::mark_fresh(&self.target);
        if let Some(parent) = self.target.parent() {
            sync_dir(parent);
        }
        if let Some(old) = old {
            let removed = fs::remove_dir_all(&old);
            registry::remove_cleanup(&old);
            removed.map_err(|e| OutputError::new(&old, e))?;
        }
        Ok(())
    }
}

impl Drop for StagedFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.work);
            registry::remove_cleanup(&self.work);
        }
    }
}

/// Moves the entries of `target` that this process committed into `work` (when `work` has
/// none of that name); returns their names.
fn carry_fresh(target: &Path, work: &Path) -> Vec<std::ffi::OsString> {
    let mut carried = Vec::new();
    let Ok(entries) = fs::read_dir(target) else {
        return carried;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let to = work.join(&name);
        if registry::is_fresh(&entry.path())
            && !to.exists()
            && fs::rename(entry.path(), &to).is_ok()
        {
            carried.push(name);
        }
    }
    carried
}

/// Puts `work` at `target`. Returns where the previous target now is (to be removed), if any.
fn swap_into_place(work: &Path, target: &Path, backup: &Path) -> io::Result<Option<PathBuf>> {
    if fs::symlink_metadata(target).is_err() {
        fs::rename(work, target)?;
        return Ok(None);
    }
    if exchange(work, target).is_ok() {
        return Ok(Some(work.to_path_buf()));
    }
    // No atomic exchange here: two renames. Between them the target is missing and `backup`
    // holds the previous complete set; the next writer restores it (remove_stale_siblings).
    fs::rename(target, backup)?;
    if let Err(e) = fs::rename(work, target) {
        let _ = fs::rename(backup, target);
        return Err(e);
    }
    Ok(Some(backup.to_path_buf()))
}

/// Swaps two paths atomically (Linux `renameat2` with `RENAME_EXCHANGE`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let a = CString::new(a.as_os_str().as_bytes())?;
    let b = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both pointers are NUL-terminated strings that live across the call.
    let r = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> io::Result<()> {
    Err(io::Error::from(io::ErrorKind::Unsupported))
}

/// `PREFIX NAME SUFFIX` beside `path` (named `NAME`), in the same folder so that a rename onto
/// `path` stays on one file system.
fn hidden_sibling(path: &Path, prefix: &str, suffix: &str) -> Result<PathBuf, OutputError> {
    let name = path
        .file_name()
        .filter(|n| *n != "." && *n != "..")
        .ok_or_else(|| {
            OutputError::new(
                path,
                io::Error::new(io::ErrorKind::InvalidInput, "not a file or folder path"),
            )
        })?;
    let mut sibling = std::ffi::OsString::from(prefix);
    sibling.push(name);
    sibling.push(suffix);
    Ok(path.with_file_name(sibling))
}

/// Flushes a folder's entries (the renames) to disk where the platform allows; best effort.
fn sync_dir(dir: &Path) {
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Whether `name` is `PREFIX NAME -DIGITS`.
fn is_sibling_of(name: &str, prefix: &str, target: &str) -> bool {
    name.strip_prefix(prefix)
        .and_then(|r| r.strip_prefix(target))
        .and_then(|r| r.strip_prefix('-'))
        .is_some_and(|pid| !pid.is_empty() && pid.chars().all(|c| c.is_ascii_digit()))
}

/// With `target`'s lock held (so no other writer of it runs, in any PID namespace): removes the
/// partial folders earlier writers left beside it, and restores a previous set left under
/// `.atoll-old-` by a writer killed between its two renames when the target is missing.
fn remove_stale_siblings(target: &Path) {
    let (Some(name), Some(parent)) = (target.file_name().and_then(|n| n.to_str()), target.parent())
    else {
        return;
    };
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let entry_name = entry.file_name();
        let Some(entry_name) = entry_name.to_str() else {
            continue;
        };
        if is_sibling_of(entry_name, STAGING_PREFIX, name) {
            let _ = fs::remove_dir_all(entry.path());
        } else if is_sibling_of(entry_name, BACKUP_PREFIX, name) {
            if fs::symlink_metadata(target).is_err() {
                let _ = fs::rename(entry.path(), target);
            } else {
                let _ = fs::remove_dir_all(entry.path());
            }
        }
    }
}

/// Removes the partial folders (`.atoll-partial-NAME-PID`) that killed writers left beside the
/// folders of `dir`, and restores or removes their `.atoll-old-NAME-PID` sets, as the next
/// writer of each would; a folder whose lock another process holds is left alone. Returns how
/// many targets were cleaned. For a folder of many outputs (an atlas's `islands/`) where a
/// killed run's target may never be written again.
///
/// ```
/// use atoll::io::output::remove_stale_partials;
/// let dir = tempfile::tempdir().unwrap();
/// std::fs::create_dir(dir.path().join(".atoll-partial-fiji-4242")).unwrap();
/// assert_eq!(remove_stale_partials(dir.path()), 1);
/// assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
/// ```
pub fn remove_stale_partials(dir: &Path) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let mut targets: Vec<String> = entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_str()?.to_string();
            let rest = name
                .strip_prefix(STAGING_PREFIX)
                .or_else(|| name.strip_prefix(BACKUP_PREFIX))?;
            let (target, pid) = rest.rsplit_once('-')?;
            (!target.is_empty() && !pid.is_empty() && pid.chars().all(|c| c.is_ascii_digit()))
                .then(|| target.to_string())
        })
        .collect();
    targets.sort();
    targets.dedup();
    targets
        .iter()
        .filter(|name| {
            let target = dir.join(name);
            // Held by a live writer: its partial folder is its own.
            let Ok(_lock) = OutputLock::acquire(&target) else {
                return false;
            };
            remove_stale_siblings(&target);
            true
        })
        .count()
}

/// With `dir`'s lock held: removes `.atoll-partial-PID` folders inside it that earlier writers
/// adding files to it left.
fn remove_inner_staging(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        if name
            .to_str()
            .and_then(|n| n.strip_prefix(STAGING_PREFIX))
            .is_some_and(|pid| !pid.is_empty() && pid.chars().all(|c| c.is_ascii_digit()))
        {
            let _ = fs::remove_dir_all(entry.path());
        }
    }
}

#[cfg(test)]
mod tests;
