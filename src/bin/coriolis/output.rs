//! Where the commands' results go: standard output, where a closed pipe (`| head`) ends the
//! output quietly; standard error for progress and notes; and files, which are checked against
//! the inputs before any work is done and written through a temporary file and a rename, so that
//! neither a refused path nor an interrupted run leaves a half-written or overwritten file (a
//! device, a FIFO, a hard-linked file or another user's is written through in place, and a
//! symbolic link is followed, not replaced).

use anyhow::{bail, Context};
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};

/// Print `text` on standard output. A closed pipe is not an error: the rest is dropped.
pub fn print(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != ErrorKind::BrokenPipe => Err(e).context("cannot write to standard output"),
        _ => Ok(()),
    }
}

/// One line on standard error (progress, notes, the final error); a closed stderr is ignored.
pub fn note(line: &str) {
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// The context of an error in an argument's value that the tube refuses (a parameter or criterion
/// it lacks): `main` exits with status 2 for it, as for the usage errors clap reports.
#[derive(Debug)]
pub struct BadArgument(pub String);

impl std::fmt::Display for BadArgument {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// `value` as pretty JSON, or an error naming the first non-finite number (which serde_json
/// would write as `null`) by its JSON pointer. Every report goes through here, in text mode too,
/// so that no command prints NaN or inf with exit status 0.
pub fn finite_json(value: &serde_json::Value) -> anyhow::Result<String> {
    if let Some(at) = coriolis::report::first_null(value) {
        bail!("the result holds a non-finite number at {at}: the model cannot represent this tube");
    }
    Ok(serde_json::to_string_pretty(value)?)
}

/// Which file a path names: its device and inode where it exists (so that hard links and
/// symbolic links are seen through), else its absolute path.
#[derive(PartialEq)]
enum Identity {
    #[cfg(unix)]
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity(path: &Path) -> Identity {
    #[cfg(unix)]
    if let Ok(metadata) = std::fs::metadata(path) {
        use std::os::unix::fs::MetadataExt;
        return Identity::Inode(metadata.dev(), metadata.ino());
    }
    if let Ok(absolute) = std::fs::canonicalize(path) {
        return Identity::Path(absolute);
    }
    let absolute = std::fs::canonicalize(directory(path)).ok().zip(path.file_name()).map(|(dir, name)| dir.join(name));
    Identity::Path(absolute.unwrap_or_else(|| path.to_path_buf()))
}

/// The directory a file `path` is in (`.` for a bare file name).
fn directory(path: &Path) -> &Path {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    }
}

/// A file a command will write, named by the option that gives it.
#[derive(Clone, Copy)]
pub struct Output<'a> {
    /// The option that names it, e.g. `--output`.
    pub flag: &'static str,
    /// Where it goes.
    pub path: &'a Path,
}

/// Refuse, before any work, an output that is one of the `inputs` or another output, or that
/// cannot be created (a directory, a missing directory).
pub fn check_outputs(inputs: &[&Path], outputs: &[Output]) -> anyhow::Result<()> {
    for (k, out) in outputs.iter().enumerate() {
        let id = identity(out.path);
        if let Some(input) = inputs.iter().find(|i| identity(i) == id) {
            bail!("{} {}: refusing to overwrite the input file {}", out.flag, out.path.display(), input.display());
        }
        if let Some(other) = outputs[..k].iter().find(|o| identity(o.path) == id) {
            bail!("{} {}: the same file as {} {}", out.flag, out.path.display(), other.flag, other.path.display());
        }
        if out.path.is_dir() {
            bail!("{} {}: is a directory, not a file", out.flag, out.path.display());
        }
        if out.path.as_os_str().to_string_lossy().ends_with(std::path::MAIN_SEPARATOR) {
            bail!(
                "{} {}: names a directory (it ends in {}), not a file",
                out.flag,
                out.path.display(),
                std::path::MAIN_SEPARATOR
            );
        }
        // The folder the file will be in: that of a symbolic link's target.
        let target = followed(out.path).with_context(|| format!("{} {}", out.flag, out.path.display()))?;
        let dir = directory(&target);
        if !dir.is_dir() {
            let why = if dir.exists() { "is not a directory" } else { "does not exist" };
            bail!("{} {}: the directory {} {why}", out.flag, out.path.display(), dir.display());
        }
        writable(out, &target)?;
    }
    Ok(())
}

/// Write `contents` to `out`, as the shell's `>` would, but whole or not at all where it can:
/// symbolic links are followed (a dangling one creates its target), a file the user may not
/// write is refused, and a regular file is written through a temporary file in its directory and
/// a rename (the old file or the complete new one; a new file gets mode 0644, a replaced one
/// keeps its permissions). A rename would give the file a new identity, so a file with other
/// hard links or another owner or group is written in place instead, as is anything that is
/// not a regular file (a device, a FIFO, a terminal). A failed write (a full disk,
/// `/dev/full`) is an error.
pub fn write(out: &Output, contents: &str) -> anyhow::Result<()> {
    let failed = || format!("{} {}: cannot write the file", out.flag, out.path.display());
    let target = followed(out.path).with_context(failed)?;
    let existing = std::fs::metadata(&target).ok();
    if let Some(metadata) = &existing {
        if metadata.is_dir() {
            bail!("{} {}: is a directory, not a file", out.flag, out.path.display());
        }
        if !metadata.is_file() {
            return in_place(&target, contents).with_context(failed);
        }
        writable(out, &target)?;
    }
    let mut builder = tempfile::Builder::new();
    builder.prefix(".coriolis-").suffix(".partial");
    let permissions = match &existing {
        Some(metadata) => Some(metadata.permissions()),
        #[cfg(unix)]
        None => Some(std::os::unix::fs::PermissionsExt::from_mode(0o644)),
        #[cfg(not(unix))]
        None => None,
    };
    if let Some(permissions) = permissions {
        builder.permissions(permissions);
    }
    let mut file = match builder.tempfile_in(directory(&target)) {
        Ok(file) => file,
        // A folder the user may not write holds a file they may: written in place, as `>` does.
        Err(_) if existing.is_some() => return in_place(&target, contents).with_context(failed),
        // The error of the temporary file names its made-up path, not the user's: say the folder.
        Err(e) => {
            let folder = directory(&target).display().to_string();
            return Err(anyhow::anyhow!("cannot create a file in the folder {folder}: {}", e.kind()))
                .with_context(failed);
        }
    };
    file.write_all(contents.as_bytes()).and_then(|()| file.as_file().sync_all()).with_context(failed)?;
    if let Some(metadata) = &existing {
        if !renaming_keeps_identity(metadata, &file.as_file().metadata().with_context(failed)?) {
            // In place, the complete new contents kept beside it until the copy is done (an
            // interrupted copy leaves them in the `.coriolis-*.partial` file).
            in_place(&target, contents).with_context(failed)?;
            return file.close().with_context(failed);
        }
    }
    file.persist(&target).map_err(|e| e.error).with_context(failed)?;
    Ok(())
}

/// Refuse `target`, the file `out` names (its links followed), if it is an existing regular file
/// that is read-only (no write permission for anyone: refused even to root, whom the shell's `>`
/// lets replace it) or that the user may not write, as the shell's `>` refuses it (opened for
/// writing, not truncated).
fn writable(out: &Output, target: &Path) -> anyhow::Result<()> {
    if let Some(metadata) = std::fs::metadata(target).ok().filter(|m| m.is_file()) {
        if metadata.permissions().readonly() {
            bail!(
                "{} {}: the file exists and is read-only (no one may write it); make it writable or name another file",
                out.flag,
                out.path.display()
            );
        }
        if let Err(e) = std::fs::OpenOptions::new().write(true).open(target) {
            bail!("{} {}: the file exists and may not be written ({e})", out.flag, out.path.display());
        }
    }
    Ok(())
}

/// `path` with its symbolic links followed, to a file that may not exist yet (the target of a
/// dangling link).
fn followed(path: &Path) -> std::io::Result<PathBuf> {
    let mut path = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&path)?;
                path = if link.is_absolute() { link } else { directory(&path).join(link) };
            }
            _ => return Ok(path),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// Write `contents` into the existing `path`, truncating it.
fn in_place(path: &Path, contents: &str) -> std::io::Result<()> {
    let mut file = std::fs::OpenOptions::new().write(true).truncate(true).open(path)?;
    file.write_all(contents.as_bytes())?;
    file.flush()
}

/// Whether a new file (`fresh`, the temporary one) renamed over `existing` is the same file to
/// its users: the only link to it, with the same owner and group.
#[cfg(unix)]
fn renaming_keeps_identity(existing: &std::fs::Metadata, fresh: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    existing.nlink() == 1 && existing.uid() == fresh.uid() && existing.gid() == fresh.gid()
}

#[cfg(not(unix))]
fn renaming_keeps_identity(_: &std::fs::Metadata, _: &std::fs::Metadata) -> bool {
    true
}

/// A progress bar on standard error for `total` steps of `what`, hidden with `quiet` or when
/// standard error is not a terminal (indicatif's default), cleared when dropped.
pub fn progress_bar(total: usize, what: &str, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total as u64);
    let style = indicatif::ProgressStyle::with_template("{msg} {wide_bar} {pos}/{len} ({eta} left)")
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}
