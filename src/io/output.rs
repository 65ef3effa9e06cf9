//! Atomic output: every product is written into a hidden staging folder inside the output
//! folder, then renamed into place only when all of them are complete. A failure or a crash
//! before [`StagedOutput::commit`] leaves no partial product behind (the staging folder is
//! removed on drop).

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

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
#[derive(Debug)]
pub struct StagedOutput {
    dir: PathBuf,
    staging: PathBuf,
    files: Vec<String>,
    committed: bool,
}

impl StagedOutput {
    /// Creates `dir` when missing and a staging folder inside it. Call this before long work so
    /// that an unwritable output folder fails fast.
    pub fn create(dir: &Path) -> Result<StagedOutput, OutputError> {
        fs::create_dir_all(dir).map_err(|e| OutputError::new(dir, e))?;
        let staging = dir.join(format!(".atoll-partial-{}", std::process::id()));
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

    /// Writes the file `name` (a plain file name) through `write`, buffered.
    pub fn write<F>(&mut self, name: &str, write: F) -> Result<(), OutputError>
    where
        F: FnOnce(&mut dyn Write) -> io::Result<()>,
    {
        let path = self.staging.join(name);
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

    /// Moves every written file into the output folder (each rename is atomic) and removes the
    /// staging folder. Returns the final paths.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        let mut done = Vec::with_capacity(self.files.len());
        for name in &self.files {
            let target = self.dir.join(name);
            fs::rename(self.staging.join(name), &target)
                .map_err(|e| OutputError::new(&target, e))?;
            done.push(target);
        }
        self.committed = true;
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

#[cfg(test)]
mod tests {
    use super::*;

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
        let names: Vec<_> = fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec!["a.json"]);
    }
}
