//! Tests of staged output: sets, refusals, locks and leftovers.
use super::*;

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// An error and its causes, as the binary prints them.
pub(super) fn chain(err: &dyn std::error::Error) -> String {
    crate::pipeline::error_chain(err)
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
    let dir = tmp.path().join("out");
    let mut out = StagedOutput::create(&dir).unwrap();
    out.write("pcd/0_pcd.ply", |w| w.write_all(b"ply")).unwrap();
    out.write("camera_poses.txt", |w| w.write_all(b"1"))
        .unwrap();
    for bad in ["../escape.txt", "/abs.txt", ""] {
        assert!(out.write(bad, |w| w.write_all(b"x")).is_err(), "{bad}");
    }
    assert!(!dir.exists(), "built beside the output folder");
    out.commit().unwrap();
    assert_eq!(names(tmp.path()), ["out"], "no partial folder or lock left");
    assert_eq!(names(&dir), ["camera_poses.txt", "pcd"]);
    assert_eq!(fs::read(dir.join("pcd/0_pcd.ply")).unwrap(), b"ply");
    assert!(!tmp.path().join("escape.txt").exists());
}

#[test]
fn nothing_lands_without_commit() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    fs::create_dir(&dir).unwrap();
    {
        let mut out = StagedOutput::create(&dir).unwrap();
        out.write("a.json", |w| w.write_all(b"{}")).unwrap();
    }
    assert_eq!(names(tmp.path()), ["out"]);
    assert!(names(&dir).is_empty());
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
fn a_new_set_replaces_every_product_of_the_previous_one() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let mut first = StagedOutput::create(&dir).unwrap();
    for name in ["report.json", "heightmap.tif", "orthophoto.tif"] {
        first
            .write(name, |w| w.write_all(br#"{"atoll_version": "0"}"#))
            .unwrap();
    }
    first.commit().unwrap();
    let mut second = StagedOutput::create(&dir).unwrap();
    second
        .write("report.json", |w| w.write_all(br#"{"atoll_version": "1"}"#))
        .unwrap();
    second.commit().unwrap();
    assert_eq!(names(&dir), ["report.json"], "stale products survived");
    assert_eq!(names(tmp.path()), ["run"]);
}

#[test]
fn a_folder_of_someone_elses_files_is_refused_and_left_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("photos");
    fs::create_dir(&dir).unwrap();
    fs::write(dir.join("holiday.jpg"), b"mine").unwrap();
    let err = StagedOutput::create(&dir).unwrap_err();
    assert!(matches!(
        err.refusal(),
        Some(OutputRefusal::NotAtollFolder { .. })
    ));
    assert!(chain(&err).contains("holiday.jpg"), "{}", chain(&err));
    let mut added = StagedOutput::update(&dir).unwrap();
    added.write("holiday.jpg", |w| w.write_all(b"x")).unwrap();
    added.write("new.json", |w| w.write_all(b"x")).unwrap();
    let err = added.commit().unwrap_err();
    assert!(chain(&err).contains("(holiday.jpg)"), "{}", chain(&err));
    assert_eq!(names(tmp.path()), ["photos"]);
    assert_eq!(names(&dir), ["holiday.jpg"]);
    let file = tmp.path().join("photos/holiday.jpg");
    let err = StagedOutput::create(&file).unwrap_err();
    assert!(matches!(err.refusal(), Some(OutputRefusal::NotAFolder)));
}

#[test]
fn a_second_writer_is_refused_while_the_first_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let first = StagedOutput::create(&dir).unwrap();
    let err = StagedOutput::create(&dir).unwrap_err();
    assert!(matches!(err.refusal(), Some(OutputRefusal::Busy { .. })));
    assert!(
        chain(&err).contains("another atoll process"),
        "{}",
        chain(&err)
    );
    assert!(StagedFolder::create(&dir).is_err());
    first.commit().unwrap();
    StagedOutput::create(&dir).unwrap().commit().unwrap();
}

#[test]
fn folders_this_process_committed_inside_are_carried_into_the_new_set() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    fs::create_dir(&dir).unwrap();
    fs::write(dir.join("report.json"), br#"{"atoll_version": "0"}"#).unwrap();
    fs::create_dir(dir.join("old-masks")).unwrap();
    let mut masks = StagedOutput::create(&dir.join("masks")).unwrap();
    masks.write("frame_0.png", |w| w.write_all(b"png")).unwrap();
    masks.commit().unwrap();
    let mut run = StagedOutput::create(&dir).unwrap();
    run.write("report.json", |w| w.write_all(b"{}")).unwrap();
    run.commit().unwrap();
    assert_eq!(names(&dir), ["masks", "report.json"]);
    assert_eq!(names(&dir.join("masks")), ["frame_0.png"]);
}

#[test]
fn a_folder_in_the_way_fails_the_commit_before_anything_moves() {
    let tmp = tempfile::tempdir().unwrap();
    fs::create_dir_all(tmp.path().join("b.tif/inside")).unwrap();
    let lock = OutputLock::acquire(tmp.path()).unwrap();
    let mut out = StagedOutput::update_locked(&lock).unwrap();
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
    let mut out = StagedOutput::update(tmp.path()).unwrap();
    out.write("a.json", |w| w.write_all(b"a")).unwrap();
    out.write("z.json", |w| w.write_all(b"z")).unwrap();
    fs::remove_file(out.staging.join("z.json")).unwrap();
    let err = out.commit().unwrap_err();
    assert_eq!(err.path, tmp.path().join("z.json"));
    assert!(names(tmp.path()).is_empty(), "{:?}", names(tmp.path()));
}

#[test]
fn partial_folders_of_killed_writers_are_removed_and_a_swapped_out_set_restored() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    // Any process id: with the lock free, no writer of "out" runs in any PID namespace.
    let stale = tmp
        .path()
        .join(format!("{STAGING_PREFIX}out-{}", std::process::id() + 1));
    fs::create_dir_all(stale.join("sub")).unwrap();
    fs::write(stale.join("heightmap.tif"), b"half").unwrap();
    let other = tmp.path().join(format!("{STAGING_PREFIX}out2-1"));
    fs::create_dir(&other).unwrap();
    // Killed between its two renames: the previous set is under .atoll-old-out-PID.
    let old = tmp.path().join(format!("{BACKUP_PREFIX}out-7"));
    fs::create_dir(&old).unwrap();
    fs::write(old.join("report.json"), br#"{"atoll_version": "0"}"#).unwrap();
    let out = StagedOutput::create(&dir).unwrap();
    assert!(!stale.exists());
    assert!(other.exists(), "another folder's partial");
    assert!(dir.join("report.json").is_file(), "previous set restored");
    assert!(!old.exists());
    out.commit().unwrap();
    assert_eq!(
        names(tmp.path()),
        [format!("{STAGING_PREFIX}out2-1"), "out".into()]
    );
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

#[test]
fn stale_lock_files_are_removed_and_held_ones_stay() {
    let dir = tempfile::tempdir().unwrap();
    // A lock file nobody holds, as a SIGKILLed run leaves it.
    fs::write(dir.path().join(format!("{LOCK_PREFIX}killed")), b"").unwrap();
    let held = OutputLock::acquire(&dir.path().join("running")).unwrap();
    assert_eq!(remove_stale_locks(dir.path()), 1);
    assert_eq!(names(dir.path()), vec![format!("{LOCK_PREFIX}running")]);
    drop(held);
    assert!(names(dir.path()).is_empty());
}
