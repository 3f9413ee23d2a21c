use super::*;

#[test]
#[cfg(unix)]
fn written_files_are_readable_by_others_unless_the_umask_says_no() {
    // Mode 0644 at creation, less the process umask: with umask 022,
    // 0666 & !022 = 0644 for a plain file and 0644 for ours.
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("x.json");
    write_atomic(&f, b"{}").unwrap();
    let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
    // What the umask leaves of 0666 for a plainly created file.
    let plain = dir.path().join("plain");
    std::fs::File::create(&plain).unwrap();
    let umasked = std::fs::metadata(&plain).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, umasked & 0o644, "{mode:o} vs {umasked:o}");
    assert_eq!(std::fs::read(&f).unwrap(), b"{}");
    // A replaced file keeps its mode (0600 stays 0600).
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
    write_atomic(&f, b"[]").unwrap();
    let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o600, "{mode:o}");
    assert_eq!(std::fs::read(&f).unwrap(), b"[]");
}

#[test]
fn io_errors_name_the_path_and_keep_the_cause() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.json");
    let e = read_to_string_capped(&missing, MIB, "a test file").unwrap_err();
    assert_eq!(e.path, missing);
    assert_eq!(e.source.kind(), std::io::ErrorKind::NotFound);
    assert!(!e.is_too_large());
    assert_eq!(
        e.to_string(),
        format!("{}: {}", missing.display(), e.source)
    );
    assert!(std::error::Error::source(&e).is_some());
    // Removing what is not there is fine.
    assert!(remove_file_if_exists(&missing).is_ok());
}

/// The entries of `dir`, sorted (to see that no temporary file is left).
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[cfg(unix)]
fn mkfifo(path: &Path) {
    let st = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs");
    assert!(st.success(), "mkfifo {}", path.display());
}

#[test]
#[cfg(unix)]
fn a_fifo_is_written_in_place_and_stays_a_fifo() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    mkfifo(&fifo);
    assert_eq!(
        output_target(&fifo).unwrap(),
        OutputTarget::InPlace(fifo.clone())
    );
    // The reader opens the FIFO and reads until the writer closes it.
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(&fifo).unwrap())
    };
    write_atomic(&fifo, b"QGC WPL 110\n").unwrap();
    assert_eq!(reader.join().unwrap(), b"QGC WPL 110\n");
    let ft = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(ft.is_fifo(), "{ft:?}");
    assert_eq!(entries(dir.path()), ["pipe"]);
}

#[test]
#[cfg(unix)]
fn a_symlink_is_followed_and_its_target_replaced_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let real_dir = dir.path().join("real");
    let link_dir = dir.path().join("links");
    std::fs::create_dir_all(&real_dir).unwrap();
    std::fs::create_dir_all(&link_dir).unwrap();
    let real = real_dir.join("plan.json");
    std::fs::write(&real, b"old").unwrap();
    // links/a -> ../real/plan.json (relative), links/b -> links/a (a chain).
    let a = link_dir.join("a");
    let b = link_dir.join("b");
    std::os::unix::fs::symlink("../real/plan.json", &a).unwrap();
    std::os::unix::fs::symlink(&a, &b).unwrap();
    assert_eq!(
        output_target(&b).unwrap(),
        OutputTarget::Replace(link_dir.join("../real/plan.json"))
    );
    write_atomic(&b, b"new").unwrap();
    assert_eq!(std::fs::read(&real).unwrap(), b"new");
    // Both links are still links, to the same places.
    assert_eq!(
        std::fs::read_link(&a).unwrap(),
        Path::new("../real/plan.json")
    );
    assert_eq!(std::fs::read_link(&b).unwrap(), a);
    // The temporary file was made in the target's directory and renamed:
    // nothing else is left in either directory.
    assert_eq!(entries(&real_dir), ["plan.json"]);
    assert_eq!(entries(&link_dir), ["a", "b"]);
    // A dangling link: its target is created.
    let dangling = link_dir.join("c");
    std::os::unix::fs::symlink("../real/new.json", &dangling).unwrap();
    write_atomic(&dangling, b"fresh").unwrap();
    assert_eq!(std::fs::read(real_dir.join("new.json")).unwrap(), b"fresh");
    assert!(std::fs::symlink_metadata(&dangling)
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
#[cfg(unix)]
fn a_symlink_to_a_fifo_writes_into_the_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    mkfifo(&fifo);
    let link = dir.path().join("out.waypoints");
    std::os::unix::fs::symlink(&fifo, &link).unwrap();
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(&fifo).unwrap())
    };
    write_atomic(&link, b"x").unwrap();
    assert_eq!(reader.join().unwrap(), b"x");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn dash_is_stdout_and_a_directory_is_refused() {
    assert_eq!(output_target(Path::new("-")).unwrap(), OutputTarget::Stdout);
    let dir = tempfile::tempdir().unwrap();
    let e = write_atomic(dir.path(), b"x").unwrap_err();
    assert_eq!(e.source.kind(), std::io::ErrorKind::IsADirectory);
    // A symlink loop is an error, not a hang.
    #[cfg(unix)]
    {
        let l1 = dir.path().join("l1");
        let l2 = dir.path().join("l2");
        std::os::unix::fs::symlink(&l2, &l1).unwrap();
        std::os::unix::fs::symlink(&l1, &l2).unwrap();
        let e = write_atomic(&l1, b"x").unwrap_err();
        assert!(e.to_string().contains("symbolic links"), "{e}");
    }
}

#[test]
fn reads_stop_at_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("ten.txt");
    std::fs::write(&f, b"0123456789").unwrap();
    // Exactly at the limit: read; one byte over: refused.
    assert_eq!(read_capped(&f, 10, "a test file").unwrap(), b"0123456789");
    let e = read_capped(&f, 9, "a test file").unwrap_err();
    assert!(e.is_too_large());
    assert_eq!(
        e.to_string(),
        format!(
            "{}: larger than 9 bytes, the limit for a test file; not read further",
            f.display()
        )
    );
    assert_eq!(size_text(16 * MIB), "16 MiB");
    // Not UTF-8: refused with the offset of the bad byte.
    std::fs::write(&f, b"ab\xffcd").unwrap();
    let e = read_to_string_capped(&f, 10, "a test file").unwrap_err();
    assert!(e.to_string().contains("offset 2"), "{e}");
}

#[test]
#[cfg(target_os = "linux")]
fn an_endless_device_is_cut_at_the_limit() {
    // /dev/zero never ends: the read stops after limit + 1 bytes.
    let t = std::time::Instant::now();
    let e = read_capped(Path::new("/dev/zero"), MIB, "a test file").unwrap_err();
    assert!(e.is_too_large(), "{e}");
    assert!(t.elapsed() < std::time::Duration::from_secs(5));
}
