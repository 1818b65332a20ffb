//! The file operations the records writer needs, behind a seam: the real filesystem ([`OsDisk`]),
//! or in tests a simulated disk ([`sim::SimDisk`]) that, as FoundationDB's simulation does, can
//! lose power between any two operations or in the middle of a write, and then keeps only what
//! was made durable (file contents fsynced, names fsynced in their folder). [`PowerCut`] does the
//! same to a live agent on the real disk (`--chaos-power-cut N`): at its N-th operation it puts
//! the files back as the simulated disk says they would be after the power came back, and dies.

use std::io;
use std::path::Path;

pub trait Disk: Send + Sync {
    /// Create (or truncate) `path` and write `bytes` to it; nothing is durable yet.
    fn write_file(&self, path: &Path, bytes: &[u8]) -> io::Result<()>;
    /// Make the contents of `path` durable (fsync).
    fn sync_file(&self, path: &Path) -> io::Result<()>;
    /// Atomically replace `to` by `from`; durable once the folder is synced.
    fn rename(&self, from: &Path, to: &Path) -> io::Result<()>;
    /// Make the names in `dir` durable (fsync of the folder).
    fn sync_dir(&self, dir: &Path) -> io::Result<()>;
    fn read(&self, path: &Path) -> io::Result<Vec<u8>>;
    fn remove(&self, path: &Path) -> io::Result<()>;
}

/// The machine's filesystem.
pub struct OsDisk {
    /// Skip the fsyncs: only to measure what they cost (`--bench-state-file`).
    pub no_sync: bool,
}

impl Disk for OsDisk {
    fn write_file(&self, path: &Path, bytes: &[u8]) -> io::Result<()> {
        std::fs::write(path, bytes)
    }
    fn sync_file(&self, path: &Path) -> io::Result<()> {
        if self.no_sync {
            return Ok(());
        }
        // fsync acts on the inode, so a fresh handle syncs what the write left in the cache.
        std::fs::OpenOptions::new()
            .write(true)
            .open(path)?
            .sync_all()
    }
    fn rename(&self, from: &Path, to: &Path) -> io::Result<()> {
        std::fs::rename(from, to)
    }
    fn sync_dir(&self, dir: &Path) -> io::Result<()> {
        if self.no_sync {
            return Ok(());
        }
        std::fs::File::open(dir)?.sync_all()
    }
    fn read(&self, path: &Path) -> io::Result<Vec<u8>> {
        std::fs::read(path)
    }
    fn remove(&self, path: &Path) -> io::Result<()> {
        std::fs::remove_file(path)
    }
}

/// The machine's disk, mirrored in a [`sim::SimDisk`] whose power goes at the `ops`-th
/// operation: then the files on the real disk are made what survived in the simulation, and
/// the process aborts, as a robot whose battery died mid-save.
pub struct PowerCut {
    os: OsDisk,
    sim: sim::SimDisk,
}

impl PowerCut {
    /// `existing`: files already on disk (durable, as after a clean shutdown).
    pub fn new(ops: u64, existing: &[&Path]) -> PowerCut {
        let sim = sim::SimDisk::default();
        for p in existing {
            if let Ok(bytes) = std::fs::read(p) {
                sim.preload(p, bytes);
            }
        }
        sim.cut_after(Some(ops));
        PowerCut {
            os: OsDisk { no_sync: false },
            sim,
        }
    }

    fn mirror(
        &self,
        sim: io::Result<()>,
        os: impl FnOnce(&OsDisk) -> io::Result<()>,
    ) -> io::Result<()> {
        if sim.is_err() {
            self.sim.power_loss();
            for (path, bytes) in self.sim.files() {
                match bytes {
                    Some(b) => {
                        let _ = std::fs::write(&path, b);
                    }
                    None => {
                        let _ = std::fs::remove_file(&path);
                    }
                }
            }
            tracing::error!("power cut (--chaos-power-cut): the disk is what survived it");
            std::process::abort();
        }
        os(&self.os)
    }
}

impl Disk for PowerCut {
    fn write_file(&self, path: &Path, bytes: &[u8]) -> io::Result<()> {
        self.mirror(self.sim.write_file(path, bytes), |d| {
            d.write_file(path, bytes)
        })
    }
    fn sync_file(&self, path: &Path) -> io::Result<()> {
        self.mirror(self.sim.sync_file(path), |d| d.sync_file(path))
    }
    fn rename(&self, from: &Path, to: &Path) -> io::Result<()> {
        self.mirror(self.sim.rename(from, to), |d| d.rename(from, to))
    }
    fn sync_dir(&self, dir: &Path) -> io::Result<()> {
        self.mirror(self.sim.sync_dir(dir), |d| d.sync_dir(dir))
    }
    fn read(&self, path: &Path) -> io::Result<Vec<u8>> {
        self.os.read(path)
    }
    fn remove(&self, path: &Path) -> io::Result<()> {
        self.mirror(self.sim.remove(path), |d| d.remove(path))
    }
}

pub mod sim {
    //! A disk whose power can be cut. Every operation spends one unit of a budget; the one that
    //! finds it spent fails as a power loss (a write then leaves only its first half). After
    //! [`SimDisk::power_loss`], each file holds what was last fsynced and each name is what was
    //! last fsynced in its folder: the weakest guarantees POSIX gives, which ext4 and xfs can
    //! exhibit.

    use super::Disk;
    use std::collections::HashMap;
    use std::io;
    use std::path::{Path, PathBuf};
    use std::sync::Mutex;

    #[derive(Default, Clone)]
    struct Inode {
        data: Vec<u8>,
        synced: Vec<u8>,
    }

    #[derive(Default)]
    struct State {
        inodes: Vec<Inode>,
        names: HashMap<PathBuf, usize>,
        durable_names: HashMap<PathBuf, usize>,
        /// Every name ever used (to tell which files must not exist after a power loss).
        known: std::collections::HashSet<PathBuf>,
        budget: Option<u64>,
        lost_power: bool,
    }

    #[derive(Default)]
    pub struct SimDisk(Mutex<State>);

    fn cut() -> io::Error {
        io::Error::other("power lost")
    }

    impl SimDisk {
        /// Lose power at the `ops`-th operation from now (None: never).
        pub fn cut_after(&self, ops: Option<u64>) {
            self.0.lock().unwrap().budget = ops;
        }

        /// A file that was on the disk, durably, before the simulation began.
        pub fn preload(&self, path: &Path, bytes: Vec<u8>) {
            let mut s = self.0.lock().unwrap();
            s.inodes.push(Inode {
                data: bytes.clone(),
                synced: bytes,
            });
            let i = s.inodes.len() - 1;
            s.names.insert(path.to_path_buf(), i);
            s.durable_names.insert(path.to_path_buf(), i);
            s.known.insert(path.to_path_buf());
        }

        /// Every file the simulation has seen: its contents now, or None if it does not exist.
        pub fn files(&self) -> Vec<(PathBuf, Option<Vec<u8>>)> {
            let s = self.0.lock().unwrap();
            s.known
                .iter()
                .map(|p| (p.clone(), s.names.get(p).map(|i| s.inodes[*i].data.clone())))
                .collect()
        }

        /// The power comes back: only what was durable remains.
        pub fn power_loss(&self) {
            let mut s = self.0.lock().unwrap();
            s.names = s.durable_names.clone();
            for i in s.inodes.iter_mut() {
                i.data = i.synced.clone();
            }
            s.budget = None;
            s.lost_power = false;
        }

        fn spend(s: &mut State) -> io::Result<()> {
            if s.lost_power {
                return Err(cut());
            }
            match s.budget.as_mut() {
                Some(0) => {
                    s.lost_power = true;
                    Err(cut())
                }
                Some(n) => {
                    *n -= 1;
                    Ok(())
                }
                None => Ok(()),
            }
        }

        fn inode(s: &State, path: &Path) -> io::Result<usize> {
            s.names
                .get(path)
                .copied()
                .ok_or_else(|| io::Error::from(io::ErrorKind::NotFound))
        }
    }

    impl Disk for SimDisk {
        fn write_file(&self, path: &Path, bytes: &[u8]) -> io::Result<()> {
            let mut s = self.0.lock().unwrap();
            let was_down = s.lost_power;
            let spent = Self::spend(&mut s);
            if was_down {
                return spent;
            }
            let i = match s.names.get(path) {
                Some(i) => *i,
                None => {
                    s.inodes.push(Inode::default());
                    let i = s.inodes.len() - 1;
                    s.names.insert(path.to_path_buf(), i);
                    s.known.insert(path.to_path_buf());
                    i
                }
            };
            let n = if spent.is_err() {
                bytes.len() / 2
            } else {
                bytes.len()
            };
            s.inodes[i].data = bytes[..n].to_vec();
            spent
        }
        fn sync_file(&self, path: &Path) -> io::Result<()> {
            let mut s = self.0.lock().unwrap();
            Self::spend(&mut s)?;
            let i = Self::inode(&s, path)?;
            s.inodes[i].synced = s.inodes[i].data.clone();
            Ok(())
        }
        fn rename(&self, from: &Path, to: &Path) -> io::Result<()> {
            let mut s = self.0.lock().unwrap();
            Self::spend(&mut s)?;
            let i = Self::inode(&s, from)?;
            s.names.remove(from);
            s.names.insert(to.to_path_buf(), i);
            s.known.insert(to.to_path_buf());
            Ok(())
        }
        fn sync_dir(&self, dir: &Path) -> io::Result<()> {
            let mut s = self.0.lock().unwrap();
            Self::spend(&mut s)?;
            let here = |p: &PathBuf| p.parent() == Some(dir);
            s.durable_names.retain(|p, _| !here(p));
            let names: Vec<_> = s
                .names
                .iter()
                .filter(|(p, _)| here(p))
                .map(|(p, i)| (p.clone(), *i))
                .collect();
            s.durable_names.extend(names);
            Ok(())
        }
        fn read(&self, path: &Path) -> io::Result<Vec<u8>> {
            let s = self.0.lock().unwrap();
            Ok(s.inodes[Self::inode(&s, path)?].data.clone())
        }
        fn remove(&self, path: &Path) -> io::Result<()> {
            let mut s = self.0.lock().unwrap();
            Self::spend(&mut s)?;
            Self::inode(&s, path)?;
            s.names.remove(path);
            Ok(())
        }
    }
}
