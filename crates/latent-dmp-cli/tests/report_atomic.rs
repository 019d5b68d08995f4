//! Atomic writes: a failing writer leaves the previous file intact and no temporary file.

use std::fs;
use std::io::{self, Write};

use latent_dmp_cli::fsio::{leftover_temp_files, write_atomic, write_atomic_with};

#[test]
fn failing_writer_keeps_previous_file_and_leaves_no_temp() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.md");
    write_atomic(&path, b"previous complete report\n").unwrap();
    let err = write_atomic_with(&path, |w| {
        // Enough bytes to pass the buffer and reach the temporary file on disk.
        w.write_all(&vec![b'x'; 64 * 1024])?;
        w.flush()?;
        Err::<(), io::Error>(io::Error::other("simulated failure midway"))
    })
    .unwrap_err();
    assert_eq!(err.to_string(), "simulated failure midway");
    assert_eq!(fs::read(&path).unwrap(), b"previous complete report\n");
    assert!(leftover_temp_files(&path).unwrap().is_empty());
    assert_eq!(
        fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only the target remains"
    );
}

#[test]
fn failing_writer_on_new_file_creates_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("new.svg");
    let r = write_atomic_with(&path, |w| {
        w.write_all(b"<svg")?;
        Err::<(), io::Error>(io::Error::other("stop"))
    });
    let e = r.unwrap_err();
    assert!(e.to_string().contains("stop"), "{e}");
    assert!(!path.exists());
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn panicking_writer_keeps_previous_file_and_leaves_no_temp() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("index.html");
    write_atomic(&path, b"old").unwrap();
    let p = path.clone();
    let joined = std::thread::spawn(move || {
        let _ = write_atomic_with(&p, |w| -> io::Result<()> {
            w.write_all(b"half")?;
            w.flush()?;
            panic!("writer panicked");
        });
    })
    .join();
    assert!(joined.is_err(), "the writer panicked");
    assert_eq!(fs::read(&path).unwrap(), b"old");
    assert!(leftover_temp_files(&path).unwrap().is_empty());
}

#[test]
fn writer_success_replaces_content_completely() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fig.svg");
    write_atomic(&path, &vec![b'a'; 100_000]).unwrap();
    write_atomic_with(&path, |w| w.write_all(b"short")).unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"short");
    assert!(leftover_temp_files(&path).unwrap().is_empty());
}

#[test]
fn concurrent_writers_each_leave_a_complete_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("shared.txt");
    let handles: Vec<_> = (0..8u8)
        .map(|k| {
            let p = path.clone();
            std::thread::spawn(move || write_atomic(&p, &vec![b'0' + k; 10_000]).unwrap())
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
    let content = fs::read(&path).unwrap();
    assert_eq!(content.len(), 10_000);
    assert!(
        content.iter().all(|&b| b == content[0]),
        "one writer's bytes, whole"
    );
    assert!(leftover_temp_files(&path).unwrap().is_empty());
}
