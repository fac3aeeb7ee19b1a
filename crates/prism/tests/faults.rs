//! Fault injection: every way a user (or the machine) can make `prism`
//! fail, answered with a message and an exit status, never a panic, a
//! hang, a partial file or a clobbered one. The rows of issue 22's table
//! come first, then the environment's faults (permissions, a full disk,
//! signals). Tests that cannot make their fault happen here (root reads
//! any file; no tmpfs without mount rights) say so on standard output and
//! pass.

mod common;

use common::{prism, prism_cmd, stderr, stdout, temp_dir};
use std::fs;
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

/// A failure of `prism` that is not a crash: exit 2 and no panic text.
fn assert_refused(o: &Output) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        !e.contains("panicked") && !e.contains("internal error"),
        "{e}"
    );
}

/// Names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn is_root() -> bool {
    // Root reads a file whose permissions forbid it; nobody else does.
    let dir = temp_dir("root-probe");
    let f = dir.path().join("probe");
    fs::write(&f, "x").unwrap();
    fs::set_permissions(&f, fs::Permissions::from_mode(0o000)).unwrap();
    fs::read(&f).is_ok()
}

fn skip(test: &str, why: &str) {
    println!("SKIPPED {test}: {why}");
}

const NFF: &str = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nhither 1\nresolution 32 24\n\
b 0 0 0\nl 1 1 1\nf 1 0 0 1 0 0 0 1\ns 0 0 0 1\n";

fn nff_dir(name: &str) -> tempfile::TempDir {
    let dir = temp_dir(name);
    fs::write(dir.path().join("s.nff"), NFF).unwrap();
    dir
}

// --- The table's rows ---------------------------------------------------

#[test]
fn dev_null_stays_a_device() {
    let dir = nff_dir("devnull");
    let o = prism(&["render", "s.nff", "-o", "/dev/null", "-q"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
}

#[test]
fn a_fifo_is_written_through_and_stays_a_fifo() {
    let dir = nff_dir("fifo");
    let fifo = dir.path().join("pipe");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        return skip("a_fifo_is_written_through", "mkfifo is not available");
    }
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            fs::File::open(fifo)
                .unwrap()
                .read_to_end(&mut bytes)
                .unwrap();
            bytes
        })
    };
    let o = prism(&["render", "s.nff", "-o", "pipe", "-q"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = reader.join().unwrap();
    assert_eq!(&bytes[1..4], b"PNG", "a FIFO without an extension gets PNG");
    assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

#[test]
fn a_symlink_is_followed_and_kept() {
    let dir = nff_dir("symlink");
    fs::create_dir(dir.path().join("real")).unwrap();
    fs::write(dir.path().join("real/out.png"), "old").unwrap();
    std::os::unix::fs::symlink("real/out.png", dir.path().join("link.png")).unwrap();
    let o = prism(&["render", "s.nff", "-o", "link.png", "-q"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let link = fs::symlink_metadata(dir.path().join("link.png")).unwrap();
    assert!(link.file_type().is_symlink());
    let img = fs::read(dir.path().join("real/out.png")).unwrap();
    assert_eq!(&img[1..4], b"PNG");
    assert_eq!(names(&dir.path().join("real")), ["out.png"]);
}

#[test]
fn an_error_past_column_65536_is_windowed_and_check_goes_on() {
    let dir = temp_dir("longline");
    let body = "s 0 0 0 1\n".repeat(8000).replace('\n', " ");
    let text = format!("{}{body}oops 1 2 3\n", NFF.replace("s 0 0 0 1\n", ""));
    fs::write(dir.path().join("long.nff"), text).unwrap();
    fs::write(dir.path().join("good.nff"), NFF).unwrap();
    let o = prism(&["check", "long.nff", "good.nff"], dir.path());
    assert_refused(&o);
    let e = stderr(&o);
    let first = e.lines().next().unwrap();
    assert!(first.starts_with("long.nff:11:"), "{first}");
    let col: usize = first.split(':').nth(2).unwrap().parse().unwrap();
    assert!(col > 65_536, "{first}");
    let lines: Vec<&str> = e.lines().collect();
    let (source, caret) = (lines[1], lines[2]);
    let at = caret.find('^').unwrap();
    assert!(source.chars().count() < 200, "{source}");
    let under: String = source.chars().skip(at).take(4).collect();
    assert_eq!(under, "oops", "{e}");
    let out = stdout(&o);
    assert!(out.contains("long.nff: refused"), "{out}");
    assert!(out.contains("good.nff: ok"), "{out}");
}

#[test]
fn bad_outputs_are_refused_before_the_scene_is_read() {
    // The scene is broken too: the output's error must come first and
    // alone, so nothing was read or rendered.
    let dir = temp_dir("outputs");
    fs::write(dir.path().join("bad.nff"), "s 0 0 zero 1\n").unwrap();
    for (out, says) in [
        ("out.jpg", "`.jpg`"),
        ("missing_dir/x.png", "does not exist"),
        ("noext", "no extension"),
    ] {
        let o = prism(&["render", "bad.nff", "-o", out], dir.path());
        assert_refused(&o);
        let e = stderr(&o);
        assert!(e.contains(says), "{out}: {e}");
        assert!(!e.contains("bad.nff:"), "{out}: the scene was read: {e}");
    }
    assert_eq!(names(dir.path()), ["bad.nff"]);
}

#[test]
fn invalid_utf8_does_not_shift_lines_or_columns() {
    let dir = temp_dir("utf8");
    // Eight invalid bytes on line 1 and one on line 3, before the error.
    let text = b"# \xff\xfe\xfd\xfc\xc0\xc1\xf5\xf8 comment\ns 0 0 0 1\n# \xe9\ns 0 0 zero 1\n";
    fs::write(dir.path().join("s.nff"), text).unwrap();
    let o = prism(&["check", "s.nff"], dir.path());
    assert_refused(&o);
    let e = stderr(&o);
    assert!(e.contains("s.nff:4:7: error: "), "{e}");
    assert!(!e.contains("s.nff:5:"), "{e}");
    assert!(e.contains(" 4 | s 0 0 zero 1\n"), "{e}");
}

#[test]
fn a_closed_stdout_ends_quietly() {
    let dir = nff_dir("pipe");
    for args in [&["info", "s.nff"][..], &["check", "s.nff"][..]] {
        // The reader goes away before prism writes anything. Another test's
        // child, forked in between, can hold the pipe's read end open for a
        // moment (until its exec), and then the write succeeds: so the
        // closed pipe must be seen in at least one of a few tries, and
        // every try must end quietly.
        let mut closed_seen = false;
        for _ in 0..10 {
            let mut child = prism_cmd(args, dir.path())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            drop(child.stdout.take());
            let o = child.wait_with_output().unwrap();
            let e = stderr(&o);
            assert!(e.is_empty(), "{args:?}: {e}");
            match o.status.code() {
                Some(141) => {
                    closed_seen = true;
                    break;
                }
                Some(0) => {}
                other => panic!("{args:?}: exit {other:?}"),
            }
        }
        assert!(closed_seen, "{args:?}: never exited 141");
    }
}

#[test]
fn doubling_instances_fail_fast_with_the_chain() {
    let dir = temp_dir("instances");
    for i in 1..40 {
        fs::write(
            dir.path().join(format!("l{i}.ray")),
            format!(
                "#ray_file l{}.ray\n#ray_file_instance 0\n#ray_file_instance 0\n",
                i + 1
            ),
        )
        .unwrap();
    }
    fs::write(
        dir.path().join("l40.ray"),
        "#material 0 0 0 0 0 0 1 1 1 0 0 0 1 0 0 0 1 -1 !m!\n#shape_sphere 0 0 0 0 1\n",
    )
    .unwrap();
    fs::write(
        dir.path().join("top.ray"),
        "// top\n#camera 0 0 5 0 0 -1 0 1 0 0.5\n#light_dir 1 1 1 1 1 1 1 1 1 0 0 -1\n#ray_file l1.ray\n#ray_file_instance 0\n",
    )
    .unwrap();
    for cmd in ["check", "render", "info"] {
        let o = prism(
            &[cmd, "top.ray", "-o", "t.png"][..if cmd == "render" { 4 } else { 2 }],
            dir.path(),
        );
        assert_refused(&o);
        let e = stderr(&o);
        assert!(e.contains("more than the limit"), "{cmd}: {e}");
        assert!(e.contains("placed by: top.ray -> "), "{cmd}: {e}");
    }
    assert!(!dir.path().join("t.png").exists());
}

#[test]
fn check_refuses_what_render_refuses() {
    let dir = temp_dir("camera");
    fs::write(
        dir.path().join("up.nff"),
        NFF.replace("up 0 1 0", "up 0 0 0"),
    )
    .unwrap();
    fs::write(dir.path().join("good.nff"), NFF).unwrap();
    let o = prism(&["check", "up.nff", "good.nff"], dir.path());
    assert_refused(&o);
    assert!(stderr(&o).contains("up` vector"), "{}", stderr(&o));
    // At the line that breaks it, as every other input problem.
    let line = NFF.lines().position(|l| l.starts_with("up ")).unwrap() + 1;
    assert!(
        stderr(&o).contains(&format!(
            "up.nff:{line}:1: error: the `up` vector (0, 0, 0)"
        )),
        "{}",
        stderr(&o)
    );
    let out = stdout(&o);
    assert!(out.contains("up.nff: refused"), "{out}");
    assert!(out.contains("good.nff: ok"), "{out}");
    let o = prism(&["render", "up.nff", "-o", "x.png"], dir.path());
    assert_refused(&o);
    assert!(!dir.path().join("x.png").exists());
}

#[test]
fn endless_and_oversized_inputs_are_refused() {
    let dir = temp_dir("endless");
    let o = prism(&["check", "/dev/zero"], dir.path());
    assert_refused(&o);
    assert!(stderr(&o).contains("device"), "{}", stderr(&o));
    // A pipe is read up to the limit.
    let fifo = dir.path().join("in.nff");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        let writer = {
            let fifo = fifo.clone();
            std::thread::spawn(move || {
                use std::io::Write;
                let mut f = fs::OpenOptions::new().write(true).open(fifo).unwrap();
                let _ = f.write_all(NFF.repeat(100).as_bytes());
            })
        };
        let o = prism(&["check", "in.nff", "--max-input-size", "1K"], dir.path());
        writer.join().unwrap();
        assert_refused(&o);
        assert!(stderr(&o).contains("--max-input-size"), "{}", stderr(&o));
    }
    // A regular file over the limit, then under a raised one.
    fs::write(dir.path().join("big.nff"), NFF.repeat(20)).unwrap();
    let o = prism(&["check", "big.nff", "--max-input-size", "1K"], dir.path());
    assert_refused(&o);
    assert!(stderr(&o).contains("input size limit"), "{}", stderr(&o));
    let o = prism(&["check", "big.nff", "--max-input-size", "1M"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn silent_mesh_and_number_problems_are_named_with_their_place() {
    let dir = temp_dir("numbers");
    let write = |name: &str, text: &str| fs::write(dir.path().join(name), text).unwrap();
    write("short.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n");
    write("uv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1 2/5/9 3\n");
    write(
        "nan.obj",
        "v 0 0 0\nv nan 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 1 3 4\n",
    );
    write(
        "big.obj",
        "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 1 3 4\n",
    );
    write(
        "big.ply",
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1e39 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 0 2 3\n",
    );
    write("radius.nff", &NFF.replace("s 0 0 0 1", "s 0 0 0 1e308"));
    let cases = [
        (
            "short.obj",
            "short.obj:5:1: warning: a face needs 3 vertices",
        ),
        (
            "uv.obj",
            "uv.obj:4:1: warning: texture coordinate index out of range",
        ),
        (
            "nan.obj",
            "nan.obj:2:1: warning: vertex 2: `nan` is not a finite number",
        ),
        (
            "big.obj",
            "big.obj:2:1: warning: vertex 2: `1e39` is out of range",
        ),
        (
            "big.ply",
            "big.ply:11:1: warning: vertex 1 has a coordinate that is not a finite number",
        ),
    ];
    for (file, says) in cases {
        let o = prism(&["check", file], dir.path());
        assert!(o.status.success(), "{file}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{file}: {}", stderr(&o));
        let o = prism(&["check", "--strict", file], dir.path());
        assert_refused(&o);
    }
    let o = prism(&["check", "radius.nff"], dir.path());
    assert_refused(&o);
    assert!(
        stderr(&o).contains("radius.nff:11:9: error: ")
            && stderr(&o).contains("`1e308` is out of range"),
        "{}",
        stderr(&o)
    );
    let o = prism(
        &["render", "short.obj", "--time", "nan", "-o", "t.png"],
        dir.path(),
    );
    assert_refused(&o);
    assert!(
        stderr(&o).contains("time NaN is not a finite number"),
        "{}",
        stderr(&o)
    );
}

// --- The environment's faults -------------------------------------------

#[test]
fn an_unreadable_include_is_an_error_at_the_include() {
    if is_root() {
        return skip(
            "an_unreadable_include",
            "running as root, which reads files whatever their permissions",
        );
    }
    let dir = temp_dir("unreadable");
    fs::write(
        dir.path().join("top.ray"),
        "// top\n#camera 0 0 5 0 0 -1 0 1 0 0.5\n#ray_file part.ray\n#ray_file_instance 0\n",
    )
    .unwrap();
    let part = dir.path().join("part.ray");
    fs::write(&part, "#shape_sphere 0 0 0 0 1\n").unwrap();
    fs::set_permissions(&part, fs::Permissions::from_mode(0o000)).unwrap();
    let o = prism(&["check", "top.ray"], dir.path());
    assert_refused(&o);
    assert!(stderr(&o).contains("top.ray:3:"), "{}", stderr(&o));
    assert!(stderr(&o).contains("ermission"), "{}", stderr(&o));
}

#[test]
fn a_full_disk_fails_without_a_partial_file() {
    let dir = nff_dir("full");
    let mnt = dir.path().join("small");
    fs::create_dir(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&mnt)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        return skip(
            "a_full_disk",
            "cannot mount a small tmpfs here (needs root and mount rights)",
        );
    }
    fs::write(mnt.join("out.pfm"), "old").unwrap();
    // 320×240 floats: 900 KiB, more than the 64 KiB the disk holds.
    let o = prism(
        &[
            "render",
            "s.nff",
            "--width",
            "320",
            "--height",
            "240",
            "-o",
            "small/out.pfm",
            "-q",
        ],
        dir.path(),
    );
    let listing = names(&mnt);
    let old = fs::read(mnt.join("out.pfm")).ok();
    let _ = Command::new("umount").arg(&mnt).status();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot write small/out.pfm"),
        "{}",
        stderr(&o)
    );
    assert_eq!(listing, ["out.pfm"]);
    assert_eq!(old.as_deref(), Some(&b"old"[..]));
}

#[test]
fn a_read_only_folder_is_refused_before_rendering() {
    if is_root() {
        return skip(
            "a_read_only_folder",
            "running as root, which writes into read-only folders",
        );
    }
    let dir = nff_dir("readonly");
    let ro = dir.path().join("ro");
    fs::create_dir(&ro).unwrap();
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
    let o = prism(&["render", "s.nff", "-o", "ro/out.png"], dir.path());
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
    assert_refused(&o);
    assert!(stderr(&o).contains("ermission"), "{}", stderr(&o));
    assert!(names(&ro).is_empty());
}

#[test]
fn an_output_that_is_a_directory_is_refused_and_kept() {
    let dir = nff_dir("outdir");
    fs::create_dir(dir.path().join("out.png")).unwrap();
    let o = prism(&["render", "s.nff", "-o", "out.png"], dir.path());
    assert_refused(&o);
    assert!(stderr(&o).contains("is a directory"), "{}", stderr(&o));
    assert!(dir.path().join("out.png").is_dir());
    assert_eq!(names(dir.path()), ["out.png", "s.nff"]);
}

#[test]
fn an_include_through_a_symlink_loop_is_an_error() {
    let dir = temp_dir("linkloop");
    fs::write(
        dir.path().join("top.ray"),
        "// top\n#camera 0 0 5 0 0 -1 0 1 0 0.5\n#ray_file loop.ray\n#ray_file_instance 0\n",
    )
    .unwrap();
    std::os::unix::fs::symlink("loop2.ray", dir.path().join("loop.ray")).unwrap();
    std::os::unix::fs::symlink("loop.ray", dir.path().join("loop2.ray")).unwrap();
    // And a link back to the including file: an include cycle.
    fs::write(
        dir.path().join("self.ray"),
        "// self\n#camera 0 0 5 0 0 -1 0 1 0 0.5\n#ray_file me.ray\n#ray_file_instance 0\n",
    )
    .unwrap();
    std::os::unix::fs::symlink("self.ray", dir.path().join("me.ray")).unwrap();
    let o = prism(&["check", "top.ray", "self.ray"], dir.path());
    assert_refused(&o);
    let e = stderr(&o);
    assert!(e.contains("top.ray:3:"), "{e}");
    assert!(e.contains("include cycle"), "{e}");
}

#[test]
fn an_image_too_large_for_memory_is_refused_before_allocating() {
    let dir = nff_dir("memory");
    let o = prism(
        &[
            "render", "s.nff", "--width", "200000", "--height", "200000", "-o", "x.png",
        ],
        dir.path(),
    );
    assert_refused(&o);
    assert!(stderr(&o).contains("more than the limit"), "{}", stderr(&o));
    assert!(!dir.path().join("x.png").exists());
}

#[test]
fn sigterm_exits_143_without_a_temporary_file() {
    let dir = nff_dir("sigterm");
    let mut child = prism_cmd(
        &[
            "render",
            "s.nff",
            "--width",
            "1200",
            "--height",
            "900",
            "--samples",
            "64",
            "-o",
            "o.png",
            "-q",
        ],
        dir.path(),
    )
    .spawn()
    .unwrap();
    // Wait until the output's temporary file exists: the render is under way.
    while names(dir.path()).len() < 2 {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    signal(&child, "TERM");
    let status = child.wait().unwrap();
    if status.success() {
        return skip("sigterm_exits_143", "the render finished before the signal");
    }
    assert_eq!(status.code(), Some(143));
    assert_eq!(names(dir.path()), ["s.nff"]);
}

#[test]
fn sigint_at_twenty_moments_never_leaves_a_file_or_a_corrupt_one() {
    sigint_at_delays(
        "render",
        &["--width", "400", "--height", "300", "--samples", "4"],
        "out.pfm",
        20,
        25,
    );
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "kill -{name}");
}

/// Renders `n` times, sending SIGINT after 0, `step`, 2·`step`, … ms:
/// each run either finished (exit 0, a complete image) or was stopped
/// (exit 130, nothing but the scene in the folder).
fn sigint_at_delays(name: &str, size: &[&str], out: &str, n: u64, step: u64) {
    let dir = nff_dir(name);
    let mut stopped = 0;
    for i in 0..n {
        let _ = fs::remove_file(dir.path().join(out));
        let mut args = vec!["render", "s.nff", "-q", "-o", out];
        args.extend_from_slice(size);
        let mut child = prism_cmd(&args, dir.path()).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(i * step));
        signal(&child, "INT");
        let status = child.wait().unwrap();
        let listing = names(dir.path());
        if status.signal() == Some(2) {
            // Killed before the handler was installed, which is before
            // any file is created.
            assert_eq!(listing, ["s.nff"], "run {i}");
            continue;
        }
        match status.code() {
            Some(0) => {
                assert_eq!(listing, [out, "s.nff"], "run {i}");
                let bytes = fs::read(dir.path().join(out)).unwrap();
                prism_core::render::output::decode_pfm(&bytes)
                    .unwrap_or_else(|e| panic!("run {i}: a corrupt image: {e}"));
            }
            Some(130) => {
                stopped += 1;
                assert_eq!(listing, ["s.nff"], "run {i}: a file was left");
            }
            other => panic!("run {i}: exit {other:?}"),
        }
    }
    println!("{name}: {stopped} of {n} runs stopped by SIGINT, the others finished");
}
