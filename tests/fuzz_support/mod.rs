//! The harness of `tests/fuzz_inputs.rs`: runs the `coriolis` binary in a scratch directory
//! under a time and memory limit, checks each run, and records the failures by class.

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::fmt;
use std::io::{Read, Write};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

pub mod mutate;

/// Wall time allowed per run; a run that takes longer is killed and counts as a hang.
pub const TIME_LIMIT: Duration = Duration::from_secs(20);
/// Virtual memory allowed per run (KiB, `ulimit -v`).
pub const MEMORY_LIMIT_KB: u64 = 4_000_000;
/// At most this much of a run's stdout and stderr is kept (the rest is read and dropped).
const CAPTURE_LIMIT: usize = 16 << 20;
/// Where `FUZZ_COLLECT=1` writes the failures.
pub const FAILURE_FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz_failures.txt");
/// The bundled fixtures.
pub const TUBE_FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
pub const SHAPED_FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/shaped_utube.toml");
pub const UTUBE_PROBLEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_utube.toml");
pub const LEGS_PROBLEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_legs.toml");

/// Whether failures are collected to [`FAILURE_FILE`] instead of failing the test.
pub fn collecting() -> bool {
    std::env::var("FUZZ_COLLECT").is_ok_and(|v| v == "1")
}

/// What went wrong in a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Class {
    /// Exit status 101, or a panic message on stderr.
    Panic,
    /// Killed after [`TIME_LIMIT`].
    Hang,
    /// Aborted on a failed allocation under the memory limit.
    OutOfMemory,
    /// Killed by another signal (e.g. a stack overflow's abort).
    Signal,
    /// An exit status other than 0, 1, 2 and the documented 3 (gradcheck: a check failed) and 4
    /// (optimize: no feasible design).
    ExitStatus,
    /// Exit 0 with NaN, inf or a JSON null on stdout.
    NonFinite,
    /// Exit 0 with `--json` but stdout is not JSON.
    BadJson,
    /// Non-zero exit whose stderr does not start with `error:`.
    ErrorPrefix,
    /// Non-zero exit whose stderr does not name the input file.
    ErrorWithoutFile,
    /// Non-zero exit whose stderr does not name the mutated key (or argument).
    ErrorWithoutKey,
    /// A message with a number of more than [`MAX_DIGITS`] digits (a huge or tiny value written out
    /// in full instead of in exponent form).
    LongNumber,
    /// An input file's bytes changed.
    OverwrittenInput,
}

impl fmt::Display for Class {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Class::Panic => "panic",
            Class::Hang => "hang",
            Class::OutOfMemory => "out of memory abort",
            Class::Signal => "signal",
            Class::ExitStatus => "unexpected exit status",
            Class::NonFinite => "non-finite with exit 0",
            Class::BadJson => "bad json with exit 0",
            Class::ErrorPrefix => "error without `error:` prefix",
            Class::ErrorWithoutFile => "error without file",
            Class::ErrorWithoutKey => "error without key",
            Class::LongNumber => "number written out in full",
            Class::OverwrittenInput => "overwritten input",
        })
    }
}

/// A scratch directory, removed when dropped.
pub struct Scratch {
    pub dir: PathBuf,
}

impl Scratch {
    pub fn new() -> Scratch {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("coriolis-fuzz-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch directory");
        Scratch { dir }
    }

    /// Write `bytes` to `name` in the directory; its path.
    pub fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.dir.join(name);
        std::fs::write(&path, bytes).expect("write scratch file");
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.dir).ok();
    }
}

/// One run of the binary and what it must satisfy.
pub struct Run<'a> {
    /// The command as reported, e.g. `analyze --json`.
    pub command: String,
    /// The arguments after the binary.
    pub args: Vec<String>,
    /// The working directory.
    pub dir: &'a Path,
    /// Files whose bytes must not change.
    pub inputs: Vec<PathBuf>,
    /// The file name an error message must contain (`None`: not checked).
    pub file: Option<String>,
    /// Names of which an error message must contain one (empty: not checked).
    pub keys: Vec<String>,
    /// stdout is JSON.
    pub json: bool,
    /// Close stdout at once (the reader dropped before the child writes).
    pub close_stdout: bool,
}

/// How a run ended.
pub struct Outcome {
    pub status: ExitStatus,
    pub timed_out: bool,
    pub stdout: String,
    pub stderr: String,
}

fn reader(mut source: impl Read + Send + 'static) -> JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let (mut kept, mut buffer) = (Vec::new(), vec![0u8; 1 << 16]);
        loop {
            match source.read(&mut buffer) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    let room = CAPTURE_LIMIT.saturating_sub(kept.len());
                    kept.extend_from_slice(&buffer[..n.min(room)]);
                }
            }
        }
        kept
    })
}

/// Run the binary with `args` in `dir` under `ulimit -v` and [`TIME_LIMIT`].
pub fn execute(args: &[String], dir: &Path, close_stdout: bool) -> Outcome {
    let started = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_LIMIT_KB}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_coriolis"))
        .args(args)
        .current_dir(dir)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn sh");
    let stdout = child.stdout.take().expect("stdout is piped");
    let stdout = if close_stdout {
        drop(stdout);
        None
    } else {
        Some(reader(stdout))
    };
    let stderr = reader(child.stderr.take().expect("stderr is piped"));
    let mut timed_out = false;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for the child") {
            break status;
        }
        if started.elapsed() > TIME_LIMIT {
            timed_out = true;
            child.kill().ok();
            break child.wait().expect("wait for the killed child");
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let text = |bytes: Vec<u8>| String::from_utf8_lossy(&bytes).into_owned();
    let stdout = stdout.map(|r| text(r.join().expect("stdout reader"))).unwrap_or_default();
    Outcome { status, timed_out, stdout, stderr: text(stderr.join().expect("stderr reader")) }
}

/// The most digits a number in a message may have: f64 needs 17 significant ones.
pub const MAX_DIGITS: usize = 24;

/// The first run of more than [`MAX_DIGITS`] digits and points in `text`.
pub fn long_number(text: &str) -> Option<&str> {
    text.split(|c: char| !(c.is_ascii_digit() || c == '.')).find(|run| run.len() > MAX_DIGITS)
}

/// The first `nan`, `inf` or `infinity` word (case-insensitive) in `text`, with its line.
pub fn non_finite_word(text: &str) -> Option<String> {
    text.lines().find_map(|line| {
        line.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .find(|w| ["nan", "inf", "infinity"].contains(&w.to_ascii_lowercase().as_str()))
            .map(|w| format!("`{w}` in line `{}`", shorten(line.trim(), 100)))
    })
}

/// The JSON pointer of the first null in `value`. (The binary refuses nulls with the same walk,
/// `coriolis::report::first_null`; the harness keeps its own copy so that a fault there cannot
/// hide from the judge.)
pub fn first_null(value: &serde_json::Value, at: &str) -> Option<String> {
    match value {
        serde_json::Value::Null => Some(if at.is_empty() { "/".to_string() } else { at.to_string() }),
        serde_json::Value::Array(items) => {
            items.iter().enumerate().find_map(|(i, v)| first_null(v, &format!("{at}/{i}")))
        }
        serde_json::Value::Object(map) => map.iter().find_map(|(k, v)| first_null(v, &format!("{at}/{k}"))),
        _ => None,
    }
}

/// `text` cut to `n` characters.
pub fn shorten(text: &str, n: usize) -> String {
    if text.chars().count() <= n {
        text.to_string()
    } else {
        format!("{}...", text.chars().take(n).collect::<String>())
    }
}

/// The error line of stderr (else its first line), for the report.
fn first_line(stderr: &str) -> String {
    let line =
        stderr.lines().find(|l| l.starts_with("error:")).or_else(|| stderr.lines().find(|l| !l.trim().is_empty()));
    shorten(line.unwrap_or("(empty stderr)").trim(), 160)
}

/// Everything wrong with a run, given the inputs' bytes before it.
pub fn judge(run: &Run, out: &Outcome, before: &[(PathBuf, Vec<u8>)]) -> Vec<(Class, String)> {
    let mut found = Vec::new();
    for (path, bytes) in before {
        if std::fs::read(path).ok().as_ref() != Some(bytes) {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            found.push((Class::OverwrittenInput, format!("{name} changed (exit {:?})", out.status.code())));
        }
    }
    if out.timed_out {
        found.push((Class::Hang, format!("killed after {} s", TIME_LIMIT.as_secs())));
        return found;
    }
    let stderr = &out.stderr;
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") || out.status.code() == Some(101) {
        found.push((Class::Panic, first_line(stderr)));
        return found;
    }
    let Some(code) = out.status.code() else {
        let signal = out.status.signal().unwrap_or(0);
        if stderr.contains("memory allocation of") {
            found.push((Class::OutOfMemory, format!("signal {signal}: {}", first_line(stderr))));
        } else {
            found.push((Class::Signal, format!("signal {signal}: {}", first_line(stderr))));
        }
        return found;
    };
    if code == 0 {
        if run.close_stdout {
            return found;
        }
        if let Some(word) = non_finite_word(&out.stdout) {
            found.push((Class::NonFinite, word));
        }
        if run.json {
            match serde_json::from_str::<serde_json::Value>(&out.stdout) {
                Ok(value) => {
                    if let Some(at) = first_null(&value, "") {
                        found.push((Class::NonFinite, format!("JSON null at {at}")));
                    }
                }
                Err(e) => found.push((Class::BadJson, e.to_string())),
            }
        }
        return found;
    }
    let documented = match run.args.first().map(String::as_str) {
        Some("gradcheck") => 3,
        Some("optimize") => 4,
        _ => 2,
    };
    if code > 2 && code != documented {
        found.push((Class::ExitStatus, format!("exit {code}: {}", first_line(stderr))));
    }
    if let Some(number) = long_number(stderr) {
        found.push((Class::LongNumber, format!("{}...", &number[..MAX_DIGITS])));
    }
    // Notes may come first; the error is a line of its own.
    if !stderr.lines().any(|l| l.starts_with("error:")) {
        found.push((Class::ErrorPrefix, first_line(stderr)));
    }
    // Exit 2 is clap's usage error, about an argument rather than a file.
    if let (Some(file), true) = (&run.file, code != 2) {
        if !stderr.contains(file.as_str()) {
            found.push((Class::ErrorWithoutFile, format!("lacks `{file}`: {}", first_line(stderr))));
        }
    }
    // A failed derivative check and an infeasible optimum are documented results, not input errors.
    let check_failed = code == documented;
    if !run.keys.is_empty() && !check_failed && !run.keys.iter().any(|k| stderr.contains(k.as_str())) {
        found.push((Class::ErrorWithoutKey, format!("lacks any of {:?}: {}", run.keys, first_line(stderr))));
    }
    found
}

/// One recorded failure.
struct Record {
    class: Class,
    command: String,
    mutation: String,
    detail: String,
}

/// The failures of one test, printed as a summary at the end and either collected to
/// [`FAILURE_FILE`] (`FUZZ_COLLECT=1`) or failing the test.
pub struct Log {
    test: &'static str,
    started: Instant,
    runs: Cell<usize>,
    failures: RefCell<Vec<Record>>,
}

impl Log {
    pub fn new(test: &'static str) -> Log {
        Log { test, started: Instant::now(), runs: Cell::new(0), failures: RefCell::new(Vec::new()) }
    }

    /// Run and judge one command; `mutation` describes the input for the report.
    pub fn check(&self, run: &Run, mutation: &str) {
        let before: Vec<_> =
            run.inputs.iter().map(|p| (p.clone(), std::fs::read(p).expect("input readable before the run"))).collect();
        let out = execute(&run.args, run.dir, run.close_stdout);
        self.runs.set(self.runs.get() + 1);
        for (class, detail) in judge(run, &out, &before) {
            let record = Record { class, command: run.command.clone(), mutation: mutation.to_string(), detail };
            println!("FAIL {}: {} | {} | {} | {}", self.test, record.class, record.command, mutation, record.detail);
            self.failures.borrow_mut().push(record);
        }
    }

    /// Print the summary; write the failures (collect mode) or fail if there are any.
    pub fn finish(self) {
        let failures = self.failures.into_inner();
        let mut by_class: BTreeMap<Class, usize> = BTreeMap::new();
        for f in &failures {
            *by_class.entry(f.class).or_default() += 1;
        }
        let mut summary = format!(
            "{}: {} runs in {:.1} s, {} failures",
            self.test,
            self.runs.get(),
            self.started.elapsed().as_secs_f64(),
            failures.len()
        );
        for (class, n) in &by_class {
            summary += &format!("\n  {class}: {n}");
        }
        println!("{summary}");
        if collecting() {
            append_failures(self.test, &failures);
        } else if !failures.is_empty() {
            let first: Vec<_> = failures
                .iter()
                .take(10)
                .map(|f| format!("  {} | {} | {} | {}", f.class, f.command, f.mutation, f.detail))
                .collect();
            panic!("{summary}\nfirst failures:\n{}", first.join("\n"));
        }
    }
}

/// Append `failures` to [`FAILURE_FILE`], which is emptied the first time in a process.
fn append_failures(test: &str, failures: &[Record]) {
    static FILE: OnceLock<Mutex<std::fs::File>> = OnceLock::new();
    let file = FILE.get_or_init(|| {
        let mut file = std::fs::File::create(FAILURE_FILE).expect("create the failure file");
        writeln!(file, "# class | test | command | mutation | detail").expect("write the failure file");
        Mutex::new(file)
    });
    let mut file = file.lock().expect("failure file lock");
    for f in failures {
        writeln!(file, "{} | {test} | {} | {} | {}", f.class, f.command, f.mutation, f.detail)
            .expect("write the failure file");
    }
}
