//! Process-wide bookkeeping of outputs being written: what to remove should the process be
//! interrupted (Ctrl-C, SIGTERM), and which folders this process finished (so that an enclosing
//! output set carries them along).
//!
//! These lists are global on purpose: a signal handler has no caller to be handed a value, and
//! must find every partial folder of the process, whichever writer made it. Which folders a
//! writer may replace is not kept here: each caller says so with a
//! [`ReplacePolicy`](super::ReplacePolicy).

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Partial folders and lock files of this process, removed on an interrupting signal.
static CLEANUP: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Folders this process committed (absolute paths).
static FRESH: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn guard(m: &'static Mutex<Vec<PathBuf>>) -> MutexGuard<'static, Vec<PathBuf>> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

pub(super) fn add_cleanup(path: &Path) {
    guard(&CLEANUP).push(path.to_path_buf());
}

pub(super) fn remove_cleanup(path: &Path) {
    let mut list = guard(&CLEANUP);
    if let Some(i) = list.iter().rposition(|p| p == path) {
        list.remove(i);
    }
}

/// Holds the cleanup list still while folders are swapped, so that a signal arriving then
/// waits for the swap to end instead of removing a folder half-way through it.
pub(super) fn hold_cleanup() -> MutexGuard<'static, Vec<PathBuf>> {
    guard(&CLEANUP)
}

pub(super) fn mark_fresh(dir: &Path) {
    guard(&FRESH).push(absolute(dir));
}

/// Whether this process committed `dir`.
pub(super) fn is_fresh(dir: &Path) -> bool {
    let dir = absolute(dir);
    guard(&FRESH).contains(&dir)
}

/// Removes every registered partial folder and lock file (best effort).
fn clean_up(list: &[PathBuf]) {
    for p in list.iter().rev() {
        if p.is_dir() {
            let _ = fs::remove_dir_all(p);
        } else {
            let _ = fs::remove_file(p);
        }
    }
}

/// On SIGINT (Ctrl-C) and SIGTERM, removes this process's partial folders and lock files and
/// exits with 128 + the signal number (130, 143), as a shell reports a process killed by it.
/// Call once, early in `main`. A folder being swapped into place at that instant is finished
/// first. SIGKILL cannot be caught: its leftovers are removed by the next writer of the folder.
pub fn install_signal_cleanup() -> std::io::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::Builder::new()
        .name("atoll-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let list = hold_cleanup();
                clean_up(&list);
                std::process::exit(128 + signal);
            }
        })?;
    Ok(())
}
