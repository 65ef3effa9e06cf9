//! Output safety (issue 14): a run's output folder holds one consistent set, foreign folders and
//! inputs are never overwritten, a second writer is refused, and interrupted runs leave no
//! partial folder.

mod common;

use common::{files_below, repo_root, Harness};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;

/// A small synthetic scene, made once per test binary.
fn scene() -> &'static Path {
    static CELL: OnceLock<PathBuf> = OnceLock::new();
    CELL.get_or_init(|| common::small_scene("output-safety", 5))
}

fn run_into(h: &Harness, out: &Path, extra: &[&str]) -> common::Run {
    let mut args = vec![
        "run".to_string(),
        scene().display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "-q".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    h.atoll(&args)
}

/// Hidden entries (partial folders, locks) in `dir`.
fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with('.'))
                .collect()
        })
        .unwrap_or_default()
}

fn one_error_line(run: &common::Run) -> String {
    let stderr = run.stderr();
    assert_eq!(run.code(), 1, "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    stderr
}

#[test]
fn a_rerun_leaves_no_stale_product_of_the_earlier_run() {
    let h = Harness::new();
    let out = h.path("run");
    run_into(&h, &out, &[]).success();
    assert!(
        out.join("heightmap.tif").is_file(),
        "{:?}",
        files_below(&out)
    );
    run_into(&h, &out, &["--no-products"]).success();
    assert_eq!(files_below(&out), ["report.json"]);
    assert!(hidden(h.root()).is_empty(), "{:?}", hidden(h.root()));
}

#[test]
fn a_folder_of_someone_elses_files_is_refused_unless_forced() {
    let h = Harness::new();
    let out = h.path("mine");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("notes.txt"), b"my notes").unwrap();
    let stderr = one_error_line(&run_into(&h, &out, &[]));
    assert!(stderr.contains("notes.txt"), "{stderr}");
    assert!(stderr.contains("--force"), "{stderr}");
    assert_eq!(files_below(&out), ["notes.txt"]);
    // measure and compare too.
    let s = scene();
    let measure = h.atoll([
        "measure".as_ref(),
        "--tracking".as_ref(),
        s.join("footage/tracking.json").as_os_str(),
        "--reconstruction".as_ref(),
        s.join("reconstruction").as_os_str(),
        "--masks".as_ref(),
        s.join("masks").as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(one_error_line(&measure).contains("notes.txt"));
    // A folder atoll wrote is replaced whole; --force replaces a foreign one.
    run_into(&h, &out, &["--force", "--no-products"]).success();
    assert_eq!(files_below(&out), ["report.json"]);
    run_into(&h, &out, &["--no-products"]).success();
}

#[test]
fn compare_refuses_to_overwrite_a_foreign_comparison() {
    let h = Harness::new();
    let run = h.path("run");
    run_into(&h, &run, &[]).success();
    let out = h.path("theirs");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("comparison.json"), b"{\"theirs\": 1}").unwrap();
    let outline = repo_root().join("samples/liberty/outline.geojson");
    let compare = |extra: &[&str]| {
        let mut args = vec![
            "compare".to_string(),
            run.display().to_string(),
            outline.display().to_string(),
            "--out".into(),
            out.display().to_string(),
            "-q".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        h.atoll(&args)
    };
    let stderr = one_error_line(&compare(&[]));
    assert!(stderr.contains("comparison.json"), "{stderr}");
    assert_eq!(
        std::fs::read(out.join("comparison.json")).unwrap(),
        b"{\"theirs\": 1}"
    );
    compare(&["--force"]).success();
    // Beside the run's own report (the default), no --force is needed, and the run stays.
    h.atoll([
        "compare".as_ref(),
        run.as_os_str(),
        outline.as_os_str(),
        "-q".as_ref(),
    ])
    .success();
    assert!(run.join("report.json").is_file() && run.join("comparison.json").is_file());
}

#[test]
fn an_out_that_is_a_file_says_so() {
    let h = Harness::new();
    let out = h.path("report.txt");
    std::fs::write(&out, b"keep me").unwrap();
    let stderr = one_error_line(&run_into(&h, &out, &[]));
    assert!(stderr.contains("is a file, not a folder"), "{stderr}");
    assert!(!stderr.contains("os error"), "{stderr}");
    assert_eq!(std::fs::read(&out).unwrap(), b"keep me");
}

#[test]
fn an_out_in_or_around_the_inputs_is_refused() {
    let h = Harness::new();
    let copy = h.path("scene");
    for rel in files_below(scene()) {
        let target = copy.join(&rel);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::copy(scene().join(&rel), target).unwrap();
    }
    let before = files_below(&copy);
    for out in [
        copy.join("masks"),
        copy.join("reconstruction/run"),
        copy.clone(),
    ] {
        let run = h.atoll([
            "run".as_ref(),
            copy.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--force".as_ref(),
            "-q".as_ref(),
        ]);
        let stderr = one_error_line(&run);
        assert!(stderr.contains(&out.display().to_string()), "{stderr}");
        assert!(stderr.contains("the input"), "{stderr}");
    }
    assert_eq!(files_below(&copy), before, "the scene changed");
    // Inside the scene, beside its inputs, is fine.
    h.atoll([
        "run".as_ref(),
        copy.as_os_str(),
        "--out".as_ref(),
        copy.join("runs/first").as_os_str(),
        "--no-products".as_ref(),
        "-q".as_ref(),
    ])
    .success();
    assert!(copy.join("runs/first/report.json").is_file());
}

#[test]
fn a_second_writer_of_one_output_is_refused() {
    let h = Harness::new();
    let out = h.path("run");
    // This test process holds the output's lock, as a running atoll would.
    let lock = atoll::io::output::OutputLock::acquire(&out).unwrap();
    let stderr = one_error_line(&run_into(&h, &out, &[]));
    assert!(stderr.contains("another atoll process"), "{stderr}");
    assert!(!out.exists());
    drop(lock);
    run_into(&h, &out, &["--no-products"]).success();
}

/// Starts `atoll run` and waits until its partial folder exists; `None` when the run ended
/// first.
fn start_and_catch_partial(h: &Harness, out: &Path) -> Option<std::process::Child> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_atoll"))
        .args(["run".as_ref(), scene().as_os_str(), "--out".as_ref()])
        .arg(out)
        .arg("-q")
        .current_dir(h.root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("atoll starts");
    loop {
        if hidden(h.root())
            .iter()
            .any(|n| n.starts_with(".atoll-partial-"))
        {
            return Some(child);
        }
        if child.try_wait().expect("wait").is_some() {
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
}

fn signal(child: &std::process::Child, signal: libc::c_int) {
    let pid = libc::pid_t::try_from(child.id()).expect("a pid");
    // SAFETY: kill(2) with our own child's pid and a valid signal number; no memory involved.
    assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
}

#[test]
fn sigterm_and_ctrl_c_remove_the_partial_folder() {
    for (name, sig, code) in [("TERM", libc::SIGTERM, 143), ("INT", libc::SIGINT, 130)] {
        let h = Harness::new();
        let out = h.path("run");
        let mut child = (0..10)
            .find_map(|_| start_and_catch_partial(&h, &out))
            .expect("caught a run while it wrote");
        signal(&child, sig);
        let status = child.wait().expect("wait");
        assert_eq!(status.code(), Some(code), "SIG{name}: {status}");
        assert!(
            hidden(h.root()).is_empty(),
            "SIG{name}: {:?}",
            hidden(h.root())
        );
    }
}

#[test]
fn a_killed_runs_leftovers_are_removed_by_the_next_run() {
    let h = Harness::new();
    let out = h.path("run");
    let mut child = (0..10)
        .find_map(|_| start_and_catch_partial(&h, &out))
        .expect("caught a run while it wrote");
    signal(&child, libc::SIGKILL);
    child.wait().expect("wait");
    assert!(!hidden(h.root()).is_empty(), "SIGKILL cannot be cleaned up");
    run_into(&h, &out, &["--no-products"]).success();
    assert!(hidden(h.root()).is_empty(), "{:?}", hidden(h.root()));
    assert_eq!(files_below(&out), ["report.json"]);
}

#[test]
fn an_out_that_is_a_symbolic_link_is_refused_and_left_alone() {
    // Before: the link, dangling or to a folder, was silently replaced by a plain folder.
    let h = Harness::new();
    let target = h.path("real");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep.txt"), b"mine").unwrap();
    for (name, to) in [("live", target.clone()), ("dangling", h.path("nowhere"))] {
        let link = h.path(name);
        std::os::unix::fs::symlink(&to, &link).unwrap();
        let run = run_into(&h, &link, &["--force"]);
        assert_eq!(run.code(), 1, "{}", run.stderr());
        let line = one_error_line(&run);
        assert!(line.contains("this is a symbolic link"), "{line}");
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
    }
    assert_eq!(std::fs::read(target.join("keep.txt")).unwrap(), b"mine");
    assert_eq!(std::fs::read_dir(&target).unwrap().count(), 1);
}
