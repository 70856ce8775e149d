//! Writing a run's files as one set, never over an input.
//!
//! Every output of a run is written to an exclusive temporary (`O_EXCL`, a name with the
//! process id, the time and a counter) in its target's folder; only when all are written
//! and synced are they renamed into place, one after another (each rename is atomic, and
//! the renames of a set follow each other within microseconds). Any error before that
//! removes every temporary. A target that exists and is not a regular file (a FIFO,
//! `/dev/stdout`, `/dev/full`) is written in place instead, and a symbolic link is written
//! through (its target is replaced, the link kept). A target that is one of the run's
//! inputs (compared by canonical path) is refused.
//!
//! [`DirLock`] serialises writers of one folder (an advisory `flock` on
//! `<dir>/.synth.lock`, released when the process ends, however it ends): `synth solve`
//! holds it on its output folders from listing the generated modules to the last rename, so
//! that two solves into one folder never lose a `lib.rs` entry. Under the lock, temporaries
//! left by a process that no longer runs (killed in its write window) are removed.

use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The name of the lock file [`DirLock`] takes in an output folder.
pub const LOCK_FILE: &str = ".synth.lock";
/// What every temporary's name ends with.
const TMP_SUFFIX: &str = ".synth-tmp";

/// Why a set of outputs could not be written.
#[derive(Debug)]
pub enum WriteError {
    /// A target is one of the run's inputs.
    WouldOverwriteInput {
        /// The target as given.
        target: PathBuf,
        /// The input it resolves to.
        input: PathBuf,
    },
    /// Two targets of one set are the same file.
    DuplicateTarget(PathBuf),
    /// A file system operation failed.
    Io {
        /// What was being done.
        what: &'static str,
        /// On which path.
        path: PathBuf,
        /// The error.
        source: io::Error,
    },
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WriteError::WouldOverwriteInput { target, input } => write!(
                f,
                "refusing to write {}: it is the input {}; nothing was written (choose another output folder or name)",
                crate::diag::shown(target),
                crate::diag::shown(input)
            ),
            WriteError::DuplicateTarget(p) => write!(
                f,
                "two outputs of one run would be the same file {}; nothing was written",
                crate::diag::shown(p)
            ),
            WriteError::Io { what, path, source } => {
                write!(f, "cannot {what} {}: {source}", crate::diag::shown(path))
            }
        }
    }
}

impl std::error::Error for WriteError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            WriteError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

fn io_err(what: &'static str, path: &Path) -> impl FnOnce(io::Error) -> WriteError + use<> {
    let path = path.to_path_buf();
    move |source| WriteError::Io { what, path, source }
}

/// The folder a file path lives in (`.` for a bare name).
pub fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Where writing `path` lands: symbolic links followed; for a file that does not exist
/// yet, its folder's canonical path joined with its name.
fn resolve(path: &Path) -> PathBuf {
    if let Ok(p) = fs::canonicalize(path) {
        return p;
    }
    match (fs::canonicalize(parent_dir(path)), path.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => path.to_path_buf(),
    }
}

/// An advisory lock on an output folder, held until dropped.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

impl DirLock {
    /// Creates `dir` if needed and takes its lock, waiting for another writer to finish;
    /// then removes temporaries that dead processes left there.
    pub fn acquire(dir: &Path) -> Result<DirLock, WriteError> {
        fs::create_dir_all(dir).map_err(io_err("create the folder", dir))?;
        let path = dir.join(LOCK_FILE);
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(io_err("open the lock file", &path))?;
        file.lock().map_err(io_err("lock", &path))?;
        remove_stale_temporaries(dir);
        Ok(DirLock { _file: file })
    }

    /// Locks every distinct folder of `dirs`, in a fixed order (no two writers deadlock).
    pub fn acquire_all<'a>(
        dirs: impl IntoIterator<Item = &'a Path>,
    ) -> Result<Vec<DirLock>, WriteError> {
        let mut canon: Vec<PathBuf> = Vec::new();
        for d in dirs {
            fs::create_dir_all(d).map_err(io_err("create the folder", d))?;
            canon.push(fs::canonicalize(d).map_err(io_err("resolve", d))?);
        }
        canon.sort();
        canon.dedup();
        canon.iter().map(|d| DirLock::acquire(d)).collect()
    }
}

/// The process id a temporary's name records, if it is one of ours.
fn temporary_owner(name: &str) -> Option<u32> {
    let stem = name.strip_prefix('.')?.strip_suffix(TMP_SUFFIX)?;
    let (_, tail) = stem.rsplit_once(".p")?;
    tail.split('-').next()?.parse().ok()
}

fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temporary_owner) else {
            continue;
        };
        let alive = Path::new("/proc").join(pid.to_string()).exists();
        if !alive && Path::new("/proc/self").exists() {
            let _ = fs::remove_file(entry.path());
        }
    }
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Creates an exclusive temporary beside `target` (which is already resolved).
fn create_temporary(target: &Path) -> Result<(PathBuf, File), WriteError> {
    let dir = parent_dir(target);
    let name = target
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let mut last = None;
    for _ in 0..16 {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(
            ".{name}.p{}-{nanos:x}-{n}{TMP_SUFFIX}",
            std::process::id()
        ));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(io_err("create a temporary file for", target)(e)),
        }
    }
    Err(io_err("create a temporary file for", target)(
        last.unwrap_or_else(|| io::Error::other("no free temporary name")),
    ))
}

/// One output being written: to a temporary renamed at [`Pending::commit`], or, for a
/// target that is not a regular file, in place.
#[derive(Debug)]
pub struct Pending {
    target: PathBuf,
    tmp: Option<PathBuf>,
    file: Option<io::BufWriter<File>>,
    /// Takes writes after the file was finished (none are made).
    sink: io::Sink,
}

impl Pending {
    /// Opens `path` for writing (see the module doc).
    pub fn open(path: &Path) -> Result<Pending, WriteError> {
        let target = resolve(path);
        fs::create_dir_all(parent_dir(&target)).map_err(io_err("create the folder of", path))?;
        let special = fs::metadata(&target).is_ok_and(|m| !m.is_file());
        if special {
            let f = OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(io_err("open", path))?;
            return Ok(Pending {
                target,
                tmp: None,
                file: Some(io::BufWriter::new(f)),
                sink: io::sink(),
            });
        }
        let (tmp, f) = create_temporary(&target)?;
        Ok(Pending {
            target,
            tmp: Some(tmp),
            file: Some(io::BufWriter::new(f)),
            sink: io::sink(),
        })
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut dyn Write {
        match self.file.as_mut() {
            Some(f) => f,
            None => &mut self.sink,
        }
    }

    /// Flushes and syncs the data (for a temporary), leaving the rename to [`Self::commit`].
    fn finish_writing(&mut self) -> Result<(), WriteError> {
        if let Some(f) = self.file.as_mut() {
            f.flush().map_err(io_err("write", &self.target))?;
            if self.tmp.is_some() {
                f.get_ref()
                    .sync_all()
                    .map_err(io_err("write", &self.target))?;
            }
        }
        self.file = None;
        Ok(())
    }

    /// Finishes the output: renames the temporary over the target.
    pub fn commit(mut self) -> Result<(), WriteError> {
        self.finish_writing()?;
        self.rename()
    }

    fn rename(&mut self) -> Result<(), WriteError> {
        if let Some(tmp) = self.tmp.take() {
            fs::rename(&tmp, &self.target).map_err(|e| {
                let _ = fs::remove_file(&tmp);
                io_err("rename a temporary file onto", &self.target)(e)
            })?;
        }
        Ok(())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        self.file = None;
        if let Some(tmp) = self.tmp.take() {
            let _ = fs::remove_file(tmp);
        }
    }
}

/// The files one run writes, with the inputs they must not replace.
#[derive(Debug, Default)]
pub struct OutputSet {
    files: Vec<(PathBuf, Vec<u8>)>,
    inputs: Vec<PathBuf>,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        OutputSet::default()
    }

    /// An input of the run: no output may resolve to it.
    pub fn protect(&mut self, input: &Path) -> &mut Self {
        self.inputs.push(input.to_path_buf());
        self
    }

    /// Adds the output `path` with `bytes`.
    pub fn add(&mut self, path: &Path, bytes: impl Into<Vec<u8>>) -> &mut Self {
        self.files.push((path.to_path_buf(), bytes.into()));
        self
    }

    /// Refuses a set that would write over an input or write one file twice.
    pub fn check(&self) -> Result<(), WriteError> {
        check_targets(self.files.iter().map(|(p, _)| p.as_path()), &self.inputs)
    }

    /// Writes every file to a temporary, then renames them all; on any error, nothing of
    /// the set is left behind (every temporary removed, no target touched).
    pub fn commit(self) -> Result<(), WriteError> {
        self.check()?;
        let mut pending = Vec::with_capacity(self.files.len());
        for (path, bytes) in &self.files {
            let mut p = Pending::open(path)?;
            if p.tmp.is_some() {
                p.writer().write_all(bytes).map_err(io_err("write", path))?;
                p.finish_writing()?;
            }
            pending.push((p, bytes));
        }
        // Regular files first (their temporaries are complete), then in-place targets.
        for (p, _) in pending.iter_mut().filter(|(p, _)| p.tmp.is_some()) {
            p.rename()?;
        }
        for (p, bytes) in pending.iter_mut().filter(|(p, _)| p.file.is_some()) {
            let target = p.target.clone();
            p.writer()
                .write_all(bytes)
                .map_err(io_err("write", &target))?;
            p.finish_writing()?;
        }
        Ok(())
    }
}

/// Checks that no target resolves to an input or to another target.
pub fn check_targets<'a>(
    targets: impl IntoIterator<Item = &'a Path>,
    inputs: &[PathBuf],
) -> Result<(), WriteError> {
    let inputs: Vec<(PathBuf, &PathBuf)> = inputs.iter().map(|i| (resolve(i), i)).collect();
    let mut seen: Vec<PathBuf> = Vec::new();
    for t in targets {
        let r = resolve(t);
        if let Some((_, input)) = inputs.iter().find(|(ri, _)| *ri == r) {
            return Err(WriteError::WouldOverwriteInput {
                target: t.to_path_buf(),
                input: (*input).clone(),
            });
        }
        if seen.contains(&r) {
            return Err(WriteError::DuplicateTarget(t.to_path_buf()));
        }
        seen.push(r);
    }
    Ok(())
}

/// Writes one file (see the module doc), refusing to replace any of `inputs`.
pub fn write_file(
    path: &Path,
    bytes: impl Into<Vec<u8>>,
    inputs: &[&Path],
) -> Result<(), WriteError> {
    let mut set = OutputSet::new();
    for i in inputs {
        set.protect(i);
    }
    set.add(path, bytes);
    set.commit()
}
