//! An interrupted run's unfinished outputs (`remove_unfinished`). Alone in its test binary:
//! it clears every unfinished output of the process, which would be other tests' too.

use std::io::Write;

use weldcheck_record::{AtomicFile, remove_unfinished};

/// The temporary files in `dir`.
fn temps(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.ends_with(".tmp")).collect()
}

#[test]
fn an_interrupt_removes_the_outputs_being_written_and_keeps_the_finished_ones() {
    let dir = tempfile::tempdir().unwrap();
    let mut done = AtomicFile::create(&dir.path().join("done.csv")).unwrap();
    done.write_all(b"whole").unwrap();
    done.commit().unwrap();
    // Committed or dropped, an output is no longer unfinished: nothing to remove.
    drop(AtomicFile::create(&dir.path().join("dropped.csv")).unwrap());
    assert_eq!(remove_unfinished().0, 0);
    // Two being written when the interrupt comes: both temporary files go, neither output
    // appears (the writer's commit then fails), the finished one stays whole.
    let mut half = AtomicFile::create(&dir.path().join("half.csv")).unwrap();
    half.write_all(b"ha").unwrap();
    let other = AtomicFile::create(&dir.path().join("other.csv")).unwrap();
    assert_eq!(temps(dir.path()).len(), 2);
    let (removed, guard) = remove_unfinished();
    drop(guard);
    assert_eq!(removed, 2);
    assert!(temps(dir.path()).is_empty(), "{:?}", temps(dir.path()));
    assert!(half.commit().is_err());
    drop(other);
    assert!(!dir.path().join("half.csv").exists() && !dir.path().join("other.csv").exists());
    assert_eq!(std::fs::read(dir.path().join("done.csv")).unwrap(), b"whole");
}
