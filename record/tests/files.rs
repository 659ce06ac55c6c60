//! Atomic writing and listing records.

use weldcheck_record::{NotRegular, RecordError, list_records, write_atomic};

use crate::util::*;

#[test]
fn write_atomic_writes_and_replaces() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.json");
    write_atomic(&path, b"first").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"first");
    write_atomic(&path, b"second, longer").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"second, longer");
    write_atomic(&path, b"").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["out.json"], "no temporary files left");
}

#[test]
fn write_atomic_into_a_missing_folder_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/folder/out.png");
    let e = write_atomic(&path, b"x").unwrap_err();
    assert!(matches!(e, RecordError::Io { .. }), "{e:?}");
    assert_one_line(&e, &path.display().to_string());
}

#[test]
fn write_atomic_over_a_folder_fails_and_cleans_up() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("taken");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep.txt"), "k").unwrap();
    assert!(write_atomic(&target, b"x").is_err());
    assert!(target.is_dir());
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["taken"], "no temporary files left");
}

#[test]
fn write_atomic_relative_path() {
    let dir = tempfile::tempdir().unwrap();
    let nested = dir.path().join("n");
    std::fs::create_dir(&nested).unwrap();
    // A bare file name writes into the current folder; use a path relative to the temp dir
    // without changing the process's working folder (tests run in parallel).
    let rel = nested.join("./r.csv");
    write_atomic(&rel, b"ok").unwrap();
    assert_eq!(std::fs::read(nested.join("r.csv")).unwrap(), b"ok");
}

#[test]
fn list_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "one.txt", "x");
    assert_eq!(list_records(&path).unwrap().records, [path]);
}

#[test]
fn list_a_folder_sorted_csv_only() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["b.csv", "a.CSV", "c.txt", "c.csv.tmp", "d.csv"] {
        write_file(dir.path(), name, "x");
    }
    std::fs::create_dir(dir.path().join("sub.csv")).unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    write_file(&dir.path().join("sub"), "deep.csv", "x");
    let listing = list_records(dir.path()).unwrap();
    let got: Vec<String> = listing.records.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(got, ["a.CSV", "b.csv", "d.csv"]);
    // A folder named like a record is refused, not silently skipped.
    assert_eq!(listing.refused.len(), 1, "{:?}", listing.refused);
    assert!(matches!(listing.refused[0].reason, NotRegular::Folder));
    let msg = listing.refused[0].to_string();
    assert!(msg.ends_with("sub.csv: is a folder, expected a record file"), "{msg}");
}

#[test]
fn list_a_generated_set_leaves_its_manifests_out() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = "# generator = weldcheck\nfile,class,side\nrec_000000.csv,smooth,none\n";
    for name in ["manifest.csv", "manifest_0_of_4.csv", "MANIFEST.csv"] {
        write_file(dir.path(), name, manifest);
    }
    for name in ["rec_000000.csv", "manifest_x_of_4.csv", "manifests.csv", "my_manifest.csv"] {
        write_file(dir.path(), name, "x");
    }
    // A run set's label files too (`generate --runs`), but not names that only look alike.
    write_file(dir.path(), "runs.csv", "# seed = 33\nfile,welds_file,length_m\n");
    write_file(dir.path(), "run_000003_welds.csv", "position_m,rail,height_mm,wavelength_m\n");
    for name in ["run_x_welds.csv", "my_runs.csv"] {
        write_file(dir.path(), name, "x");
    }
    // A record given a label file's name is a record.
    write_file(dir.path(), "run_000004_welds.csv", "# speed_kmh = 300\ntime_s,aba_left\n0,1\n");
    let got: Vec<String> = list_records(dir.path())
        .unwrap()
        .records
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(got, ["manifest_x_of_4.csv", "manifests.csv", "my_manifest.csv", "my_runs.csv", "rec_000000.csv", "run_000004_welds.csv", "run_x_welds.csv"]);
    // Named as a file, a manifest is read like any file (and rejected by the reader).
    let m = dir.path().join("manifest.csv");
    assert_eq!(list_records(&m).unwrap().records, [m]);
    // A folder holding only a manifest has no records.
    let only = tempfile::tempdir().unwrap();
    write_file(only.path(), "manifest.csv", manifest);
    assert!(matches!(list_records(only.path()).unwrap_err(), RecordError::NoRecords { .. }));
}

#[test]
fn list_an_empty_folder() {
    let dir = tempfile::tempdir().unwrap();
    write_file(dir.path(), "notes.txt", "x");
    let e = list_records(dir.path()).unwrap_err();
    assert!(matches!(e, RecordError::NoRecords { .. }), "{e:?}");
    assert_one_line(&e, &dir.path().display().to_string());
}

#[test]
fn list_a_missing_path() {
    let dir = tempfile::tempdir().unwrap();
    let e = list_records(&dir.path().join("gone")).unwrap_err();
    assert!(matches!(e, RecordError::NotFound { .. }), "{e:?}");
}

/// Entries named like records that are not regular files are refused with their reason, without
/// being opened (a FIFO with no writer would block a reader forever); a link to a record is one.
#[cfg(unix)]
#[test]
fn list_refuses_special_entries() {
    use std::os::unix::fs::symlink;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_file(d, "real.csv", "x");
    symlink(d.join("real.csv"), d.join("link.csv")).unwrap();
    symlink(d.join("gone.csv"), d.join("dangling.csv")).unwrap();
    symlink(d.join("loop_b.csv"), d.join("loop_a.csv")).unwrap();
    symlink(d.join("loop_a.csv"), d.join("loop_b.csv")).unwrap();
    let made = std::process::Command::new("mkfifo").arg(d.join("pipe.csv")).status().unwrap();
    assert!(made.success());
    let listing = list_records(d).unwrap();
    let names = |v: Vec<&std::path::Path>| -> Vec<String> { v.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect() };
    assert_eq!(names(listing.records.iter().map(|p| p.as_path()).collect()), ["link.csv", "real.csv"]);
    assert_eq!(names(listing.refused.iter().map(|r| r.path.as_path()).collect()), ["dangling.csv", "loop_a.csv", "loop_b.csv", "pipe.csv"]);
    let r = &listing.refused;
    assert!(matches!(r[0].reason, NotRegular::DanglingLink { .. }), "{}", r[0]);
    assert!(r[0].to_string().contains("gone.csv"), "{}", r[0]);
    assert!(matches!(r[1].reason, NotRegular::BrokenLink(_)), "{}", r[1]);
    assert!(matches!(r[3].reason, NotRegular::Special("FIFO (named pipe)")), "{}", r[3]);
    for e in r {
        assert!(!e.to_string().contains('\n'), "{e}");
    }
    // Named directly, a FIFO is refused too (a listing of it alone).
    let fifo = list_records(&d.join("pipe.csv")).unwrap();
    assert!(fifo.records.is_empty() && matches!(fifo.refused[0].reason, NotRegular::Special("FIFO (named pipe)")));
    // A folder of nothing but refused entries is a listing of refusals, not "no records".
    let only = tempfile::tempdir().unwrap();
    symlink(only.path().join("gone.csv"), only.path().join("x.csv")).unwrap();
    let l = list_records(only.path()).unwrap();
    assert!(l.records.is_empty() && l.refused.len() == 1);
}

/// An entry named like a label file (`runs.csv`, `manifest.csv`) that is not a regular file is
/// refused like any other, never opened to read its header: a FIFO without a writer blocked the
/// listing (and `weldcheck detect DIR`) forever.
#[cfg(unix)]
#[test]
fn list_refuses_a_fifo_named_like_a_label_file_without_opening_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_path_buf();
    write_file(&d, "real.csv", "x");
    for name in ["runs.csv", "manifest.csv", "run_000001_welds.csv"] {
        assert!(std::process::Command::new("mkfifo").arg(d.join(name)).status().unwrap().success());
    }
    let (send, got) = std::sync::mpsc::channel();
    std::thread::spawn(move || send.send(list_records(&d).map_err(|e| e.to_string())));
    let listing = got.recv_timeout(std::time::Duration::from_secs(10)).expect("the listing opened a FIFO and blocked").unwrap();
    assert_eq!(listing.records, [dir.path().join("real.csv")]);
    let refused: Vec<String> = listing.refused.iter().map(|r| r.path.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(refused, ["manifest.csv", "run_000001_welds.csv", "runs.csv"]);
    assert!(listing.refused.iter().all(|r| matches!(r.reason, NotRegular::Special("FIFO (named pipe)"))), "{:?}", listing.refused);
}
