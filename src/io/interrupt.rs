//! Clean-up on Ctrl-C (SIGINT) and SIGTERM: the temporary files and
//! folders in progress are removed, and a folder moved aside to be replaced
//! is put back, before the process exits with status 130.
//!
//! Work in progress registers itself with a [`Pending`] guard, which
//! unregisters it when dropped. A process killed outright (SIGKILL) cannot
//! clean up; [`super::outdir`] removes its leftovers on the next run.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, Once};

#[derive(Debug, Clone)]
enum Entry {
    /// A temporary file or folder: removed.
    Temp(PathBuf),
    /// An existing output moved aside while its replacement is renamed in:
    /// put back if the replacement is not in place, else removed.
    Aside { old: PathBuf, dest: PathBuf },
}

static PENDING: Mutex<Vec<(u64, Entry)>> = Mutex::new(Vec::new());
static NEXT: Mutex<u64> = Mutex::new(0);
static INSTALL: Once = Once::new();

/// Work in progress, cleaned up if the process is interrupted while the
/// guard lives.
#[derive(Debug)]
pub struct Pending(u64);

impl Pending {
    fn register(e: Entry) -> Pending {
        install();
        let id = {
            let mut n = NEXT.lock().unwrap_or_else(|e| e.into_inner());
            *n += 1;
            *n
        };
        PENDING.lock().unwrap_or_else(|e| e.into_inner()).push((id, e));
        Pending(id)
    }

    /// A temporary file or folder, removed on interrupt.
    pub fn temp(path: &Path) -> Pending {
        Pending::register(Entry::Temp(path.to_path_buf()))
    }

    /// `old` holds what was at `dest` until the new folder is renamed in.
    pub fn aside(old: &Path, dest: &Path) -> Pending {
        Pending::register(Entry::Aside {
            old: old.to_path_buf(),
            dest: dest.to_path_buf(),
        })
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        PENDING
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .retain(|(id, _)| *id != self.0);
    }
}

fn remove(p: &Path) {
    // Other threads may still be writing into a folder: try a few times.
    for _ in 0..5 {
        let r = if p.is_dir() {
            std::fs::remove_dir_all(p)
        } else {
            std::fs::remove_file(p)
        };
        if r.is_ok() || !p.exists() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Clean up everything registered (what the signal handler does).
pub fn clean_up_all() {
    let entries: Vec<Entry> = PENDING
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .drain(..)
        .map(|(_, e)| e)
        .collect();
    for e in entries.iter().rev() {
        match e {
            Entry::Temp(p) => remove(p),
            Entry::Aside { old, dest } => {
                if old.exists() {
                    if dest.exists() {
                        remove(old);
                    } else {
                        let _ = std::fs::rename(old, dest);
                    }
                }
            }
        }
    }
}

/// Install the handler of SIGINT and SIGTERM (once): remove the work in
/// progress and exit with status 130. The `spacearm` binary calls it
/// first thing, so that every command stops on Ctrl-C whatever
/// disposition it inherited: a process started with SIGINT ignored (a
/// shell's `trap '' INT`, a background job, `nohup`) would otherwise
/// ignore it to the end, since an ignored signal stays ignored across
/// `exec`. Installing a handler replaces the inherited disposition.
pub fn install() {
    INSTALL.call_once(|| {
        // A library user may have installed a handler of their own; then
        // theirs stays and the leftovers are removed on the next run.
        let _ = ctrlc::set_handler(|| {
            clean_up_all();
            eprintln!("interrupted: the outputs in progress were removed");
            std::process::exit(130);
        });
    });
}
