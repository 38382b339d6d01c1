//! Output files that never destroy an input and never appear half-written.
//!
//! * An output path that names an input (the same file, also through a link or another
//!   spelling of the path) or another output of the same run is refused before anything
//!   is computed: [`refuse_clashes`].
//! * Every regular output file is written to a temporary file in the same folder and
//!   renamed over the final name only when it is complete ([`OutputFile`]), so an
//!   interrupted run leaves the old file (or none), never a truncated one. A path that
//!   names a pipe or a device (`--csv /dev/stdout`, a FIFO) is written in place: there is
//!   nothing to rename there.
//! * Folders of outputs (the reproduce folder) are built under a temporary name beside the
//!   final one and renamed when complete ([`OutputDir`]).
//! * [`remove_temporaries`] removes what an interrupted process leaves (a signal handler
//!   calls it: destructors do not run then).
//!
//! `what` arguments name the output in messages (an option such as `--csv`, or a
//! description).

use crate::error::{bail, Context as _, Error};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Temporary outputs of this process, removed by [`remove_temporaries`] when the process is
/// interrupted (SIGINT, SIGTERM): destructors do not run then.
static TEMPORARIES: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn register(path: &Path) {
    if let Ok(mut t) = TEMPORARIES.lock() {
        t.push(path.to_path_buf());
    }
}

fn unregister(path: &Path) {
    if let Ok(mut t) = TEMPORARIES.lock() {
        t.retain(|p| p != path);
    }
}

/// Removes every temporary output (files and folders) still registered: on an
/// interruption, nothing half-written stays behind, and earlier outputs stay as they were.
pub fn remove_temporaries() {
    if let Ok(t) = TEMPORARIES.lock() {
        for p in t.iter() {
            if p.is_dir() {
                let _ = std::fs::remove_dir_all(p);
            } else {
                let _ = std::fs::remove_file(p);
            }
        }
    }
}

/// The path as the file system resolves it: the canonical parent folder joined with the
/// file name (the file itself need not exist yet), or the path as given when the parent
/// does not exist.
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (parent.canonicalize(), path.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => path.to_path_buf(),
    }
}

/// Whether two paths name the same file: the same inode when both exist (hard links,
/// symbolic links), else the same resolved path.
pub fn same_path(a: &Path, b: &Path) -> bool {
    if let Ok(same) = same_file::is_same_file(a, b) {
        if same {
            return true;
        }
    }
    resolved(a) == resolved(b)
}

/// Refuses outputs that name an input or each other. `inputs` and `outputs` are
/// (name, path) pairs, e.g. `("--model", path)`, `("--csv", path)`.
///
/// # Errors
/// The first clash, naming both options.
pub fn refuse_clashes(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<(), Error> {
    for (k, (out_name, out)) in outputs.iter().enumerate() {
        for (in_name, input) in inputs {
            if same_path(out, input) {
                bail!(
                    "{out_name} {} is also {in_name}, an input: refusing to overwrite \
                     it; choose another output path",
                    shorten(&out.display().to_string())
                );
            }
        }
        for (other_name, other) in &outputs[..k] {
            if same_path(out, other) {
                bail!(
                    "{out_name} and {other_name} both write {}: choose different paths",
                    shorten(&out.display().to_string())
                );
            }
        }
    }
    Ok(())
}

/// Most characters of user input quoted in an error message.
pub const QUOTE_CHARS: usize = 60;

/// `text` cut to at most [`QUOTE_CHARS`] characters, with an ellipsis and the full length
/// when cut, so that an error never echoes a huge input.
pub fn shorten(text: &str) -> String {
    let n = text.chars().count();
    if n <= QUOTE_CHARS {
        text.to_string()
    } else {
        let head: String = text.chars().take(QUOTE_CHARS).collect();
        format!("{head}... ({n} characters)")
    }
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Whether `path` exists and is not a regular file (a pipe, a device such as
/// /dev/stdout): such a path is written in place.
fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

enum Target {
    /// A temporary file in the final folder, renamed over `path` by [`OutputFile::commit`].
    Temp(BufWriter<tempfile::NamedTempFile>),
    /// A pipe or device, written in place.
    Direct(BufWriter<File>),
    /// Committed.
    Done,
}

/// An output file being written: created (as a temporary file in the destination folder)
/// when the command starts, so that a missing folder or a read-only one fails before any
/// work, and put in place by [`OutputFile::commit`]. Dropped without a commit (an error,
/// a panic), the temporary file is removed and any old file of that name is untouched.
pub struct OutputFile {
    path: PathBuf,
    what: String,
    target: Target,
    /// Takes writes after the commit (there are none: `commit` consumes the file).
    sink: std::io::Sink,
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        // The temporary file removes itself when dropped; forget it here.
        if let Target::Temp(w) = &self.target {
            unregister(w.get_ref().path());
        }
    }
}

impl OutputFile {
    /// Starts writing `path`; `what` names it in errors (e.g. "--csv").
    pub fn create(path: &Path, what: &str) -> Result<Self, Error> {
        let context = || {
            format!(
                "cannot write {what} {}",
                shorten(&path.display().to_string())
            )
        };
        if path.is_dir() {
            bail!(
                "cannot write {what} {}: it is a folder",
                shorten(&path.display().to_string())
            );
        }
        let target = if is_special(path) {
            Target::Direct(BufWriter::new(
                std::fs::OpenOptions::new()
                    .write(true)
                    .open(path)
                    .with_context(context)?,
            ))
        } else {
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let tmp = tempfile::Builder::new()
                .prefix(&format!(".{name}."))
                .suffix(".partial")
                .tempfile_in(folder_of(path))
                .with_context(context)?;
            register(tmp.path());
            Target::Temp(BufWriter::new(tmp))
        };
        Ok(OutputFile {
            path: path.to_path_buf(),
            what: what.to_string(),
            target,
            sink: std::io::sink(),
        })
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut dyn Write {
        match &mut self.target {
            Target::Temp(w) => w,
            Target::Direct(w) => w,
            Target::Done => &mut self.sink,
        }
    }

    fn context(&self) -> String {
        format!(
            "cannot write {} {}",
            self.what,
            shorten(&self.path.display().to_string())
        )
    }

    /// Flushes and puts the file in place under its final name (permissions as a newly
    /// created file would have, or those of the file it replaces).
    pub fn commit(mut self) -> Result<(), Error> {
        let context = self.context();
        let target = std::mem::replace(&mut self.target, Target::Done);
        match target {
            Target::Done => Ok(()),
            Target::Direct(mut w) => w.flush().context(context),
            Target::Temp(w) => {
                let tmp = w
                    .into_inner()
                    .map_err(|e| Error::from(e.into_error()))
                    .context(context.clone())?;
                set_permissions(tmp.path(), &self.path);
                let tmp_path = tmp.path().to_path_buf();
                let result = tmp
                    .persist(&self.path)
                    .map_err(|e| Error::from(e.error))
                    .context(context);
                unregister(&tmp_path);
                result.map(|_| ())
            }
        }
    }
}

/// Gives the temporary file the permissions of the file it replaces, or 0644 (less the
/// process umask is not available portably; 0644 is the usual default) for a new one:
/// temporary files are created 0600.
fn set_permissions(tmp: &Path, final_path: &Path) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(final_path)
            .map(|m| m.permissions().mode())
            .unwrap_or(0o644);
        // Best effort: a failure leaves the file readable by its owner, still correct.
        let _ = std::fs::set_permissions(tmp, std::fs::Permissions::from_mode(mode));
    }
    #[cfg(not(unix))]
    {
        let _ = (tmp, final_path);
    }
}

/// Writes a whole file at `path` through `write` (see [`OutputFile`]).
pub fn write_file(
    path: &Path,
    what: &str,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    let mut out = OutputFile::create(path, what)?;
    let context = out.context();
    write(out.writer()).context(context)?;
    out.commit()
}

/// A temporary path in `path`'s folder with `path`'s extension, for writers that take a
/// path (the plotting backends): draw there, then [`TempPath::persist`] over `path`.
pub fn temp_path_for(path: &Path) -> Result<tempfile::TempPath, Error> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(&format!(".partial{ext}"))
        .tempfile_in(folder_of(path))
        .with_context(|| format!("cannot write {}", shorten(&path.display().to_string())))?;
    register(tmp.path());
    Ok(tmp.into_temp_path())
}

/// Moves a finished temporary file (from [`temp_path_for`]) over `path`.
pub fn persist_temp(tmp: tempfile::TempPath, path: &Path) -> Result<(), Error> {
    set_permissions(&tmp, path);
    let tmp_path = tmp.to_path_buf();
    let result = tmp
        .persist(path)
        .map_err(|e| Error::from(e.error))
        .with_context(|| format!("cannot write {}", shorten(&path.display().to_string())));
    unregister(&tmp_path);
    result
}

/// A folder of outputs built under a temporary name beside its final name and renamed
/// when complete by [`OutputDir::commit`]; dropped without a commit, it is removed.
pub struct OutputDir {
    tmp: Option<tempfile::TempDir>,
    path: PathBuf,
    what: String,
}

/// Name of the file whose presence marks a folder as an earlier output of the same
/// command, which [`OutputDir::commit`] may replace.
pub type Marker = &'static str;

impl Drop for OutputDir {
    fn drop(&mut self) {
        if let Some(t) = &self.tmp {
            unregister(t.path());
        }
    }
}

impl OutputDir {
    /// Starts the folder `path` (`what` names it in messages). An existing folder is
    /// refused unless it is empty or holds `marker` (an earlier output of this job, replaced
    /// whole at the commit); an existing file of that name is refused.
    pub fn create(path: &Path, what: &str, marker: Marker) -> Result<Self, Error> {
        let shown = format!("{what} {}", shorten(&path.display().to_string()));
        if path.exists() {
            if !path.is_dir() {
                bail!("{shown} exists and is not a folder");
            }
            let empty = std::fs::read_dir(path)
                .with_context(|| format!("cannot read {shown}"))?
                .next()
                .is_none();
            if !empty && !path.join(marker).is_file() {
                bail!(
                    "{shown} is a folder with other files in it (no {marker}): refusing to \
                     replace it; choose an empty or new folder"
                );
            }
        }
        let parent = folder_of(path);
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create the folder of {shown}"))?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".partial")
            .tempdir_in(parent)
            .with_context(|| format!("cannot create {shown}"))?;
        register(tmp.path());
        Ok(OutputDir {
            tmp: Some(tmp),
            path: path.to_path_buf(),
            what: what.to_string(),
        })
    }

    /// Where to write the folder's files until the commit.
    pub fn staging(&self) -> &Path {
        self.tmp.as_ref().map_or(&self.path, |t| t.path())
    }

    /// Puts the folder in place: an earlier folder of that name is moved aside, the new one
    /// renamed in, then the old one removed.
    pub fn commit(mut self) -> Result<(), Error> {
        let shown = format!(
            "{} {}",
            self.what,
            shorten(&self.path.display().to_string())
        );
        // (the staged folder stays registered until it is renamed into place)
        let Some(tmp) = self.tmp.take() else {
            return Ok(());
        };
        let staged = tmp.keep();
        // From here the folder is ours to rename: an interruption leaves it complete.
        set_dir_permissions(&staged);
        let old = if self.path.exists() {
            let aside = folder_of(&self.path).join(format!(
                ".{}.old-{}",
                self.path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                std::process::id()
            ));
            std::fs::rename(&self.path, &aside)
                .with_context(|| format!("cannot replace {shown}"))?;
            Some(aside)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&staged, &self.path) {
            if let Some(aside) = &old {
                // Put the earlier folder back: the run failed, the old result stands.
                let _ = std::fs::rename(aside, &self.path);
            }
            let _ = std::fs::remove_dir_all(&staged);
            return Err(Error::from(e).in_context(&format!("cannot create {shown}")));
        }
        unregister(&staged);
        if let Some(aside) = old {
            std::fs::remove_dir_all(&aside)
                .with_context(|| format!("cannot remove the earlier {}", aside.display()))?;
        }
        Ok(())
    }
}

fn set_dir_permissions(dir: &Path) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755));
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_equal_to_an_input_is_refused_also_through_another_spelling() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("rec.csv");
        std::fs::write(&input, "x").unwrap();
        let other_spelling = dir.path().join(".").join("rec.csv");
        let e = refuse_clashes(&[("recording", &input)], &[("--csv", &other_spelling)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("an input: refusing to overwrite it"), "{e}");
        let link = dir.path().join("link.csv");
        std::fs::hard_link(&input, &link).unwrap();
        assert!(refuse_clashes(&[("recording", &input)], &[("--csv", &link)]).is_err());
        let fresh = dir.path().join("new.csv");
        assert!(refuse_clashes(&[("recording", &input)], &[("--csv", &fresh)]).is_ok());
        assert!(refuse_clashes(&[], &[("--out", &fresh), ("--rail", &fresh)]).is_err());
    }

    #[test]
    fn an_uncommitted_output_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, "old\n").unwrap();
        {
            let mut f = OutputFile::create(&path, "--csv").unwrap();
            f.writer().write_all(b"half").unwrap();
            // Dropped without commit: the run failed.
        }
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        write_file(&path, "--csv", |w| w.write_all(b"new\n")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new\n");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_missing_folder_fails_at_creation() {
        let dir = tempfile::tempdir().unwrap();
        assert!(OutputFile::create(&dir.path().join("no/such/out.csv"), "--out").is_err());
    }

    #[test]
    fn an_output_folder_replaces_only_an_earlier_output() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("repro");
        let d = OutputDir::create(&out, "--out", "summary.json").unwrap();
        std::fs::write(d.staging().join("summary.json"), "{}").unwrap();
        d.commit().unwrap();
        let d = OutputDir::create(&out, "--out", "summary.json").unwrap();
        std::fs::write(d.staging().join("summary.json"), "{\"n\":2}").unwrap();
        drop(d); // interrupted: the earlier folder stands
        assert_eq!(
            std::fs::read_to_string(out.join("summary.json")).unwrap(),
            "{}"
        );
        let d = OutputDir::create(&out, "--out", "summary.json").unwrap();
        std::fs::write(d.staging().join("summary.json"), "{\"n\":3}").unwrap();
        d.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("summary.json")).unwrap(),
            "{\"n\":3}"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let other = dir.path().join("other");
        std::fs::create_dir(&other).unwrap();
        std::fs::write(other.join("notes.txt"), "mine").unwrap();
        assert!(OutputDir::create(&other, "--out", "summary.json").is_err());
    }

    #[test]
    fn long_input_is_quoted_short() {
        let s = "x".repeat(1_000_000);
        assert!(shorten(&s).len() < 100);
        assert_eq!(shorten("short"), "short");
    }
}
