//! The command line's files and streams: outputs are refused when they would replace an input
//! (checked before any work), written whole or not at all, an infeasible optimization has its
//! own exit status and keeps `--output` unwritten, and a closed standard output ends quietly.

mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// A scratch folder holding the U-tube fixture (`tube.toml`) and its optimization problem
/// (`problem.toml`, 3 evaluations, with `extra` constraints).
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str, extra: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("coriolis-outputs-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        std::fs::write(dir.join("sultan_hemp_utube.toml"), common::fixture_text()).expect("tube");
        let problem = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_utube.toml"))
            .expect("problem fixture")
            .replacen("max_evaluations = 200", "max_evaluations = 3", 1)
            .replacen("constraints = [", &format!("constraints = [{extra}"), 1);
        std::fs::write(dir.join("problem.toml"), problem).expect("problem");
        Scratch(dir)
    }

    fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    fn run(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_coriolis")).args(args).current_dir(&self.0).output().expect("runs")
    }

    /// Every file name in the folder.
    fn files(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.0)
            .expect("list")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// `args` fail with exit 1 naming `flag` and "input", and `input` keeps its bytes.
fn refused(scratch: &Scratch, args: &[&str], flag: &str, input: &Path) {
    let before = std::fs::read(input).expect("input");
    let out = scratch.run(args);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
    let message = stderr(&out);
    assert!(message.starts_with("error:") && message.contains(flag) && message.contains("input"), "{message}");
    assert_eq!(std::fs::read(input).expect("input"), before, "{args:?} changed {}", input.display());
}

#[test]
fn an_output_onto_an_input_is_refused() {
    let s = Scratch::new("onto", "");
    let tube = s.path("sultan_hemp_utube.toml");
    let problem = s.path("problem.toml");
    refused(&s, &["analyze", "sultan_hemp_utube.toml", "--svg", "sultan_hemp_utube.toml"], "--svg", &tube);
    std::fs::create_dir_all(s.path("sub")).expect("sub folder");
    refused(&s, &["analyze", "sultan_hemp_utube.toml", "--svg", "./sub/../sultan_hemp_utube.toml"], "--svg", &tube);
    let args = ["sweep", "sultan_hemp_utube.toml", "--param", "node.8.y", "--steps", "3"];
    refused(&s, &[&args[..], &["--csv", "sultan_hemp_utube.toml"]].concat(), "--csv", &tube);
    refused(&s, &["optimize", "problem.toml", "--quiet", "--output", "problem.toml"], "--output", &problem);
    refused(&s, &["optimize", "problem.toml", "--quiet", "--svg", "problem.toml"], "--svg", &problem);
    // The problem's start tube is an input too.
    refused(&s, &["optimize", "problem.toml", "--quiet", "--output", "sultan_hemp_utube.toml"], "--output", &tube);
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&tube, s.path("link.toml")).expect("symlink");
        std::fs::hard_link(&tube, s.path("hard.toml")).expect("hard link");
        refused(&s, &["analyze", "sultan_hemp_utube.toml", "--svg", "link.toml"], "--svg", &tube);
        refused(&s, &["analyze", "sultan_hemp_utube.toml", "--svg", "hard.toml"], "--svg", &tube);
    }
    // Two outputs onto one file.
    let out = s.run(&[&args[..], &["--csv", "same.out", "--svg", "same.out"]].concat());
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("same file"), "{}", stderr(&out));
}

#[test]
fn outputs_are_written_whole_and_nothing_else_is_left() {
    let s = Scratch::new("whole", "");
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--svg", "u.svg", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let svg = std::fs::read_to_string(s.path("u.svg")).expect("drawing");
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"), "{}", &svg[..svg.len().min(80)]);
    assert_eq!(s.files(), ["problem.toml", "sultan_hemp_utube.toml", "u.svg"]);
    // `--csv` names a folder: a file there is refused as such.
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--csv", "u.svg"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("--csv u.svg: exists and is not a folder"), "{}", stderr(&out));
    // A failed analysis writes nothing, and makes no CSV folder (it made an empty one).
    std::fs::write(s.path("bad.toml"), common::fixture_text().replacen("radius = 0.15", "radius = -1", 1))
        .expect("bad tube");
    let out = s.run(&["analyze", "bad.toml", "--svg", "bad.svg", "--csv", "tables/bad"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!s.path("bad.svg").exists() && !s.path("tables").exists());
    // A successful one makes the folder, its parents too.
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--csv", "tables/good"]);
    assert!(out.status.success() && s.path("tables/good/modes.csv").exists(), "{}", stderr(&out));
    // A folder under a file, and a drawing where the folder would be, are refused up front.
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--csv", "u.svg/tables"]);
    assert!(stderr(&out).contains("--csv u.svg/tables: u.svg exists and is not a folder"), "{}", stderr(&out));
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--csv", "both", "--svg", "both"]);
    assert!(!out.status.success() && !s.path("both").exists(), "{}", stderr(&out));
    // A drawing into the CSV folder that the run makes (it was refused: "does not exist").
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--csv", "tables/new", "--svg", "tables/new/u.svg"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(s.path("tables/new/u.svg").exists() && s.path("tables/new/nodes.csv").exists());
    // A file name that ends in a separator names a folder: said so (it was "Not a directory").
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--svg", "drawings/"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("--svg drawings/: names a directory (it ends in /), not a file"), "{}", stderr(&out));
}

#[test]
fn an_infeasible_optimization_exits_4_and_keeps_output_unwritten() {
    let s = Scratch::new("infeasible", "\"omega >= 1e9\", ");
    let out = s.run(&["optimize", "problem.toml", "--quiet", "--output", "best.toml"]);
    assert_eq!(out.status.code(), Some(4), "{}", stderr(&out));
    assert!(stderr(&out).contains("no feasible design") && stderr(&out).contains("--write-infeasible"));
    assert!(!s.path("best.toml").exists());
    let out = s.run(&["optimize", "problem.toml", "--quiet", "--output", "best.toml", "--write-infeasible"]);
    assert_eq!(out.status.code(), Some(4), "{}", stderr(&out));
    let written = coriolis::load_tube(&s.path("best.toml")).expect("the written tube reads back");
    assert!(written.path.segments.len() == 3);
    let header = std::fs::read_to_string(s.path("best.toml")).expect("written");
    assert!(header.lines().nth(1).is_some_and(|l| l.starts_with("# INFEASIBLE: worst scaled constraint")));
    // The feasible problem exits 0 and writes the tube, its header naming the objective.
    let s = Scratch::new("feasible", "");
    let out = s.run(&["optimize", "problem.toml", "--quiet", "--output", "best.toml"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let header = std::fs::read_to_string(s.path("best.toml")).expect("written");
    assert!(!header.contains("INFEASIBLE"), "{header}");
    assert!(header.lines().next().is_some_and(|l| l.contains(": maximize z = ")), "{header}");
}

#[test]
fn a_closed_standard_output_ends_quietly() {
    for args in [&["analyze", common::FIXTURE, "--json"][..], &["gradcheck", common::FIXTURE, "--params", "node.8.y"]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_coriolis"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawns");
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("ends");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).is_empty(), "{args:?}: {}", stderr(&out));
    }
}

/// An output path that is not a regular file is written through, never replaced: a symbolic
/// link stays a link (its file gets the result), a FIFO's reader gets the drawing, and a device
/// that refuses the bytes (a full device, made in the scratch folder) is an error.
#[cfg(unix)]
#[test]
fn links_fifos_and_devices_are_written_through_not_replaced() {
    let s = Scratch::new("special", "");
    std::fs::write(s.path("old.svg"), "old").expect("old drawing");
    std::os::unix::fs::symlink("old.svg", s.path("link.svg")).expect("symlink");
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--svg", "link.svg"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let link = std::fs::symlink_metadata(s.path("link.svg")).expect("link");
    assert!(link.file_type().is_symlink(), "the link was replaced by a file");
    assert!(std::fs::read_to_string(s.path("old.svg")).expect("target").starts_with("<svg"));

    let fifo = s.path("drawing.fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().is_ok_and(|status| status.success());
    if made {
        let reader = std::thread::spawn(move || std::fs::read_to_string(fifo).expect("fifo reads"));
        let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--svg", "drawing.fifo"]);
        assert!(out.status.success(), "{}", stderr(&out));
        // (Checked before joining: a replaced FIFO would leave its reader waiting for ever.)
        let kind = std::fs::symlink_metadata(s.path("drawing.fifo")).expect("fifo").file_type();
        assert!(std::os::unix::fs::FileTypeExt::is_fifo(&kind), "the FIFO was replaced");
        assert!(reader.join().expect("reader").starts_with("<svg"));
    }

    // A device refusing every byte, like /dev/full, made in the scratch folder (root only).
    let full = s.path("full");
    let made = Command::new("mknod").arg(&full).args(["c", "1", "7"]).stderr(Stdio::null()).status();
    if made.is_ok_and(|status| status.success()) {
        let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--svg", "full"]);
        assert_eq!(out.status.code(), Some(1), "a write to a full device succeeded: {}", stderr(&out));
        assert!(stderr(&out).contains("--svg full: cannot write"), "{}", stderr(&out));
        let kind = std::fs::symlink_metadata(&full).expect("device").file_type();
        assert!(std::os::unix::fs::FileTypeExt::is_char_device(&kind), "the device was replaced");
    }
}

/// An output is written as the shell's `>` writes it: a hard-linked file keeps its links (a
/// rename gave the name a new file and left the old drawing under the other name), a dangling
/// symbolic link creates its target and stays a link (it was replaced by a file), and a
/// read-only file is refused, to root too (whom the shell lets replace it: it was replaced).
#[cfg(unix)]
#[test]
fn outputs_keep_hard_links_dangling_links_and_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let s = Scratch::new("identity", "");
    std::fs::write(s.path("a.svg"), "old").expect("old drawing");
    std::fs::hard_link(s.path("a.svg"), s.path("b.svg")).expect("hard link");
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--svg", "b.svg"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        std::fs::read_to_string(s.path("a.svg")).expect("a").starts_with("<svg"),
        "the other link kept the old file"
    );

    std::os::unix::fs::symlink("later.svg", s.path("dangling.svg")).expect("symlink");
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--svg", "dangling.svg"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::symlink_metadata(s.path("dangling.svg")).expect("link").file_type().is_symlink());
    assert!(std::fs::read_to_string(s.path("later.svg")).expect("target").starts_with("<svg"));

    let locked = s.path("locked.svg");
    std::fs::write(&locked, "old").expect("locked drawing");
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o444)).expect("read-only");
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--svg", "locked.svg"]);
    assert!(!out.status.success(), "a read-only file was written: {}", stderr(&out));
    assert_eq!(std::fs::read_to_string(&locked).expect("locked"), "old");
    assert!(stderr(&out).contains("locked.svg: the file exists and is read-only"), "{}", stderr(&out));
    assert_eq!(std::fs::metadata(&locked).expect("locked").permissions().mode() & 0o777, 0o444);

    // A read-only file among the CSV files is refused before any of them is written (nodes.csv
    // was replaced before modes.csv was refused).
    std::fs::create_dir_all(s.path("tables")).expect("folder");
    std::fs::write(s.path("tables/nodes.csv"), "old").expect("nodes");
    std::fs::write(s.path("tables/modes.csv"), "old").expect("modes");
    std::fs::set_permissions(s.path("tables/modes.csv"), std::fs::Permissions::from_mode(0o444)).expect("read-only");
    let out = s.run(&["analyze", "sultan_hemp_utube.toml", "--csv", "tables"]);
    assert!(!out.status.success() && stderr(&out).contains("modes.csv"), "{}", stderr(&out));
    let nodes = std::fs::read_to_string(s.path("tables/nodes.csv")).expect("nodes");
    assert_eq!(nodes, "old");
}
