//! Atomic output: every product is written into a hidden staging folder inside the output
//! folder, then renamed into place only when all of them are complete. A failure or a crash
//! before [`StagedOutput::commit`] leaves no partial product behind (the staging folder is
//! removed on drop, and a staging folder left by a killed process is removed by the next
//! [`StagedOutput::create`] in the same folder). A single file is written the same way by
//! [`write_file_atomic`]: a temporary file beside it, renamed over it when complete; a whole
//! folder tree by [`StagedFolder`]: built beside its target and renamed into place.

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Name prefix of staging folders inside an output folder.
pub const STAGING_PREFIX: &str = ".atoll-partial-";

/// Could not write an output.
#[derive(Debug, thiserror::Error)]
#[error("{}", path.display())]
pub struct OutputError {
    /// The file or folder.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: io::Error,
}

impl OutputError {
    fn new(path: &Path, source: io::Error) -> OutputError {
        OutputError {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// A set of files being written into `dir`.
///
/// ```
/// use atoll::io::output::StagedOutput;
/// use std::io::Write;
/// let dir = tempfile::tempdir().unwrap();
/// let mut out = StagedOutput::create(dir.path()).unwrap();
/// out.write("report.json", |w| w.write_all(b"{}")).unwrap();
/// assert!(!dir.path().join("report.json").exists()); // staged, not yet in place
/// out.commit().unwrap();
/// assert_eq!(std::fs::read(dir.path().join("report.json")).unwrap(), b"{}");
/// ```
#[derive(Debug)]
pub struct StagedOutput {
    dir: PathBuf,
    staging: PathBuf,
    files: Vec<String>,
    committed: bool,
}

impl StagedOutput {
    /// Creates `dir` when missing and a staging folder inside it. Call this before long work so
    /// that an unwritable output folder fails fast. Staging folders of processes that no longer
    /// run (killed mid-write) are removed.
    pub fn create(dir: &Path) -> Result<StagedOutput, OutputError> {
        fs::create_dir_all(dir).map_err(|e| OutputError::new(dir, e))?;
        remove_stale_staging(dir);
        let staging = dir.join(format!("{STAGING_PREFIX}{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| OutputError::new(&staging, e))?;
        }
        fs::create_dir(&staging).map_err(|e| OutputError::new(dir, e))?;
        Ok(StagedOutput {
            dir: dir.to_path_buf(),
            staging,
            files: Vec::new(),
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
        write(&mut out)
            .and_then(|()| out.flush())
            .and_then(|()| out.get_ref().sync_all())
            .map_err(|e| OutputError::new(&self.dir.join(name), e))?;
        self.files.push(name.to_string());
        Ok(())
    }

    /// Moves every written file into the output folder and removes the staging folder. Returns
    /// the final paths.
    ///
    /// Each rename is atomic. Before the first one, every target is checked (a folder where a
    /// file must land fails here, with nothing moved); should a rename still fail, the files
    /// already moved are moved back, so the folder never holds part of a new set of products
    /// (a previous product they replaced is lost).
    pub fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        for name in &self.files {
            let target = self.dir.join(name);
            if target.is_dir() {
                return Err(OutputError::new(
                    &target,
                    io::Error::new(
                        io::ErrorKind::AlreadyExists,
                        "a folder is in the way of this product; move it and run again",
                    ),
                ));
            }
        }
        let mut done: Vec<PathBuf> = Vec::with_capacity(self.files.len());
        for name in &self.files {
            let target = self.dir.join(name);
            let moved = match target.parent() {
                Some(parent) => fs::create_dir_all(parent),
                None => Ok(()),
            }
            .and_then(|()| fs::rename(self.staging.join(name), &target));
            if let Err(e) = moved {
                for (moved, back) in done.iter().zip(&self.files) {
                    let _ = fs::rename(moved, self.staging.join(back));
                }
                return Err(OutputError::new(&target, e));
            }
            done.push(target);
        }
        self.committed = true;
        sync_dir(&self.dir);
        fs::remove_dir_all(&self.staging).map_err(|e| OutputError::new(&self.staging, e))?;
        Ok(done)
    }
}

impl Drop for StagedOutput {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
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
    let tmp = hidden_sibling(path, ".", &format!(".atoll-tmp-{}", std::process::id()))?;
    let result = fs::File::create(&tmp).and_then(|file| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        out.flush()?;
        out.get_ref().sync_all()
    });
    let result = result.and_then(|()| fs::rename(&tmp, path));
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(err(e));
    }
    if let Some(parent) = path.parent() {
        sync_dir(parent);
    }
    Ok(())
}

/// A whole folder written atomically: built under a hidden sibling `.partial-NAME-PID`, then
/// renamed into place by [`StagedFolder::commit`] (replacing a folder of that name). Dropped
/// without a commit, the partial folder is removed, so a failure leaves the target as it was.
/// For outputs made of many files in subfolders (a synthetic scene, an atlas island), where
/// [`StagedOutput`]'s flat file list does not fit.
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
}

impl StagedFolder {
    /// Creates the empty partial folder beside `target` (its parent is created when missing).
    pub fn create(target: &Path) -> Result<StagedFolder, OutputError> {
        let err = |e| OutputError::new(target, e);
        let work = hidden_sibling(target, ".partial-", &format!("-{}", std::process::id()))?;
        if work.exists() {
            fs::remove_dir_all(&work).map_err(|e| OutputError::new(&work, e))?;
        }
        fs::create_dir_all(&work).map_err(err)?;
        Ok(StagedFolder {
            target: target.to_path_buf(),
            work,
            committed: false,
        })
    }

    /// The partial folder to write into.
    pub fn path(&self) -> &Path {
        &self.work
    }

    /// Replaces the target by the partial folder: the old target is removed, then the partial
    /// folder renamed (between the two, neither exists).
    pub fn commit(mut self) -> Result<(), OutputError> {
        if self.target.exists() {
            fs::remove_dir_all(&self.target).map_err(|e| OutputError::new(&self.target, e))?;
        }
        fs::rename(&self.work, &self.target).map_err(|e| OutputError::new(&self.target, e))?;
        self.committed = true;
        if let Some(parent) = self.target.parent() {
            sync_dir(parent);
        }
        Ok(())
    }
}

impl Drop for StagedFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.work);
        }
    }
}

/// `PREFIX NAME SUFFIX` beside `path` (named `NAME`), in the same folder so that a rename onto
/// `path` stays on one file system.
fn hidden_sibling(path: &Path, prefix: &str, suffix: &str) -> Result<PathBuf, OutputError> {
    let name = path.file_name().ok_or_else(|| {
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

/// Removes `.atoll-partial-PID` folders in `dir` whose process no longer runs (Linux: no
/// `/proc/PID`). Elsewhere, or when unsure, they are left alone.
fn remove_stale_staging(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name
            .to_str()
            .and_then(|n| n.strip_prefix(STAGING_PREFIX))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = fs::remove_dir_all(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_staged_folder_replaces_its_target_or_leaves_it_alone() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("scene");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("old.txt"), "old").unwrap();
        {
            let staged = StagedFolder::create(&target).unwrap();
            fs::write(staged.path().join("new.txt"), "new").unwrap();
            // dropped: a failure before the commit
        }
        assert_eq!(names(tmp.path()), ["scene"]);
        assert_eq!(names(&target), ["old.txt"]);
        let staged = StagedFolder::create(&target).unwrap();
        fs::create_dir(staged.path().join("masks")).unwrap();
        fs::write(staged.path().join("masks/a.png"), "png").unwrap();
        staged.commit().unwrap();
        assert_eq!(names(tmp.path()), ["scene"]);
        assert_eq!(names(&target), ["masks"]);
    }

    #[test]
    fn files_in_subfolders_land_in_subfolders() {
        let tmp = tempfile::tempdir().unwrap();
        let mut out = StagedOutput::create(tmp.path()).unwrap();
        out.write("pcd/0_pcd.ply", |w| w.write_all(b"ply")).unwrap();
        out.write("camera_poses.txt", |w| w.write_all(b"1"))
            .unwrap();
        for bad in ["../escape.txt", "/abs.txt", ""] {
            assert!(out.write(bad, |w| w.write_all(b"x")).is_err(), "{bad}");
        }
        assert_eq!(names(tmp.path()).len(), 1, "only the staging folder");
        out.commit().unwrap();
        assert_eq!(names(tmp.path()), ["camera_poses.txt", "pcd"]);
        assert_eq!(fs::read(tmp.path().join("pcd/0_pcd.ply")).unwrap(), b"ply");
        assert!(!tmp.path().parent().unwrap().join("escape.txt").exists());
    }

    #[test]
    fn nothing_lands_without_commit() {
        let tmp = tempfile::tempdir().unwrap();
        {
            let mut out = StagedOutput::create(tmp.path()).unwrap();
            out.write("a.json", |w| w.write_all(b"{}")).unwrap();
        }
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 0);
    }

    #[test]
    fn commit_moves_files_into_place() {
        let tmp = tempfile::tempdir().unwrap();
        let mut out = StagedOutput::create(tmp.path()).unwrap();
        out.write("a.json", |w| w.write_all(b"{}")).unwrap();
        let err = out.write("b.json", |_| Err(io::Error::other("disk full")));
        assert!(err.unwrap_err().to_string().contains("b.json"));
        let paths = out.commit().unwrap();
        assert_eq!(paths, vec![tmp.path().join("a.json")]);
        assert_eq!(names(tmp.path()), vec!["a.json"]);
    }

    #[test]
    fn a_folder_in_the_way_fails_the_commit_before_anything_moves() {
        let tmp = tempfile::tempdir().unwrap();
        fs::create_dir_all(tmp.path().join("b.tif/inside")).unwrap();
        let mut out = StagedOutput::create(tmp.path()).unwrap();
        for name in ["a.json", "b.tif", "c.png"] {
            out.write(name, |w| w.write_all(name.as_bytes())).unwrap();
        }
        let err = out.commit().unwrap_err();
        assert_eq!(err.path, tmp.path().join("b.tif"));
        assert_eq!(names(tmp.path()), vec!["b.tif"]);
        assert!(tmp.path().join("b.tif/inside").is_dir());
    }

    #[test]
    fn a_failed_rename_moves_the_earlier_files_back() {
        // The rename of "z.json" fails (its target is a non-empty folder created after the
        // check cannot be simulated portably, so the staged file is removed instead).
        let tmp = tempfile::tempdir().unwrap();
        let mut out = StagedOutput::create(tmp.path()).unwrap();
        out.write("a.json", |w| w.write_all(b"a")).unwrap();
        out.write("z.json", |w| w.write_all(b"z")).unwrap();
        fs::remove_file(out.staging.join("z.json")).unwrap();
        let err = out.commit().unwrap_err();
        assert_eq!(err.path, tmp.path().join("z.json"));
        assert!(names(tmp.path()).is_empty(), "{:?}", names(tmp.path()));
    }

    #[test]
    fn stale_staging_of_a_dead_process_is_removed() {
        let tmp = tempfile::tempdir().unwrap();
        // No process has id u32::MAX - 1 on Linux (pid_max is at most 2^22).
        let stale = tmp.path().join(format!("{STAGING_PREFIX}{}", u32::MAX - 1));
        fs::create_dir_all(stale.join("sub")).unwrap();
        fs::write(stale.join("heightmap.tif"), b"half").unwrap();
        let other = tmp.path().join(".atoll-partial-notapid");
        fs::create_dir(&other).unwrap();
        let out = StagedOutput::create(tmp.path()).unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!stale.exists());
        }
        assert!(other.exists());
        out.commit().unwrap();
        assert!(!tmp
            .path()
            .join(format!("{STAGING_PREFIX}{}", std::process::id()))
            .exists());
    }

    #[test]
    fn atomic_file_write_replaces_only_on_success() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("plan.esp");
        fs::write(&path, b"old").unwrap();
        let err = write_file_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(err.path, path);
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert_eq!(names(tmp.path()), vec!["plan.esp"]);
        write_file_atomic(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"new");
        assert_eq!(names(tmp.path()), vec!["plan.esp"]);
        let bad = write_file_atomic(&tmp.path().join("no/such/dir/x"), |w| w.write_all(b"x"));
        assert!(bad.unwrap_err().to_string().contains("no/such/dir/x"));
    }
}
