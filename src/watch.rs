//! Waiting for files to change (`marcher watch`): the folders of the files
//! watched, so a file an editor replaces by renaming a new one over it is
//! still seen, and a burst of events taken as one change.
#![forbid(unsafe_code)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::time::Duration;

use notify::event::{AccessKind, AccessMode};
use notify::{EventKind, RecursiveMode, Watcher as _};

use crate::error::{Error, Result};

/// How long a change must be followed by no other before it counts: an
/// editor's save is often several writes and a rename.
pub const QUIET: Duration = Duration::from_millis(100);

/// Watches a set of files for changes.
#[derive(Debug)]
pub struct FileWatch {
    watcher: notify::RecommendedWatcher,
    events: Receiver<notify::Result<notify::Event>>,
    dirs: BTreeSet<PathBuf>,
    files: BTreeSet<PathBuf>,
}

fn watch_error(e: &notify::Error) -> Error {
    Error::Watch(e.to_string())
}

impl FileWatch {
    /// A watch of no files yet.
    ///
    /// # Errors
    /// [`Error::Watch`] where the system's file watcher cannot be started.
    pub fn new() -> Result<Self> {
        let (tx, events) = channel();
        let watcher = notify::recommended_watcher(move |event| {
            // The receiver is gone only when the watch is dropped.
            let _ = tx.send(event);
        })
        .map_err(|e| watch_error(&e))?;
        Ok(Self { watcher, events, dirs: BTreeSet::new(), files: BTreeSet::new() })
    }

    /// Watches `files` from now on, and no others.
    ///
    /// # Errors
    /// [`Error::Watch`] where a file's folder cannot be watched (it does not exist,
    /// or the system's watch limit is reached).
    pub fn set_files(&mut self, files: &[PathBuf]) -> Result<()> {
        let files: BTreeSet<PathBuf> = files.iter().map(|f| absolute(f)).collect::<Result<_>>()?;
        let dirs: BTreeSet<PathBuf> =
            files.iter().filter_map(|f| f.parent().map(Path::to_path_buf)).collect();
        for d in self.dirs.difference(&dirs) {
            // A folder removed since is no longer watched anyway.
            let _ = self.watcher.unwatch(d);
        }
        for d in dirs.difference(&self.dirs) {
            self.watcher
                .watch(d, RecursiveMode::NonRecursive)
                .map_err(|e| Error::Watch(format!("cannot watch {}: {e}", d.display())))?;
        }
        self.dirs = dirs;
        self.files = files;
        Ok(())
    }

    /// Blocks until a watched file is written, made, renamed or removed, then
    /// until `quiet` passes without another such event; the files that changed.
    /// Opening and reading a file is not a change.
    ///
    /// # Errors
    /// [`Error::Watch`] where the system's watcher reports an error.
    pub fn wait(&self, quiet: Duration) -> Result<Vec<PathBuf>> {
        self.wait_at_most(quiet, None)
    }

    /// As [`FileWatch::wait`], but gives up when no change has come within
    /// `limit` (an empty list), so a caller can change the files it watches.
    ///
    /// # Errors
    /// As [`FileWatch::wait`].
    pub fn wait_at_most(&self, quiet: Duration, limit: Option<Duration>) -> Result<Vec<PathBuf>> {
        let stopped = || Error::Watch("the file watcher stopped".into());
        let mut changed = BTreeSet::new();
        loop {
            let event = if changed.is_empty() {
                match limit {
                    None => self.events.recv().map_err(|_| stopped())?,
                    Some(limit) => match self.events.recv_timeout(limit) {
                        Ok(event) => event,
                        Err(RecvTimeoutError::Timeout) => return Ok(Vec::new()),
                        Err(RecvTimeoutError::Disconnected) => return Err(stopped()),
                    },
                }
            } else {
                match self.events.recv_timeout(quiet) {
                    Ok(event) => event,
                    Err(RecvTimeoutError::Timeout) => break,
                    Err(RecvTimeoutError::Disconnected) => return Err(stopped()),
                }
            };
            let event = event.map_err(|e| watch_error(&e))?;
            let is_change = match event.kind {
                EventKind::Access(AccessKind::Close(AccessMode::Write)) => true,
                EventKind::Access(_) => false,
                _ => true,
            };
            if is_change {
                changed.extend(event.paths.into_iter().filter(|p| self.files.contains(p)));
            }
        }
        Ok(changed.into_iter().collect())
    }
}

fn absolute(path: &Path) -> Result<PathBuf> {
    std::path::absolute(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_and_a_replacement_are_changes_and_other_files_are_not() {
        let dir = crate::testing::TempDir::new("watch-unit");
        let (a, b) = (dir.join("a.scene"), dir.join("b.png"));
        std::fs::write(&a, "sphere radius=1\n").expect("write");
        let mut w = FileWatch::new().expect("watcher");
        w.set_files(&[a.clone(), b.clone()]).expect("watch");
        let writer = {
            let (dir, a) = (dir.to_path_buf(), a.clone());
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(50));
                std::fs::write(dir.join("other.txt"), "not watched").expect("write");
                std::fs::write(&a, "sphere radius=2\n").expect("write");
                std::fs::write(&a, "sphere radius=3\n").expect("write");
            })
        };
        let changed = w.wait(QUIET).expect("wait");
        writer.join().expect("writer");
        assert_eq!(changed, [absolute(&a).expect("path")], "two writes in a burst are one change");
        // An editor's save: a new file renamed over the old one.
        std::fs::write(dir.join(".b.png.tmp"), "new").expect("write");
        std::fs::rename(dir.join(".b.png.tmp"), &b).expect("rename");
        assert_eq!(w.wait(QUIET).expect("wait"), [absolute(&b).expect("path")]);
    }
}
