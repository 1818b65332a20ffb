//! What an agent remembers across its own restart: its records table, in a small file written
//! atomically (temp file, fsync, rename, fsync of the folder) on every change, by the beliefs
//! task (see `publish_beliefs`), never by the brain's. Records are the swarm's knowledge; if the
//! only robot holding the newest sighting crashes before gossiping it, the sighting would be
//! lost without this. The walk state, pending frames and gossip schedule are not kept: they are
//! rebuilt from the next sensor reading within a control step.
//!
//! The file is scoped to the run (`<dir>/<run>/robot-<id>.records`): a new run never reloads
//! another run's timestamps. A file that does not decode is set aside (renamed `.corrupt-<ms>`,
//! with a warning) rather than silently replaced by an empty memory.
//!
//! The file operations go through [`Disk`], so a test can cut the power at every step of a save
//! and check that what comes back is the old table or the new one (`power_loss_*` below); a full
//! disk fails the save, leaves the old file, and the caller retries.

use super::disk::{Disk, OsDisk};
use protocol::Record;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub struct StateFile {
    path: PathBuf,
    tmp: PathBuf,
    dir: PathBuf,
    disk: Arc<dyn Disk>,
}

impl StateFile {
    pub fn new(dir: &Path, run: &str, robot: u32) -> anyhow::Result<StateFile> {
        Self::with_disk(Arc::new(OsDisk { no_sync: false }), dir, run, robot)
    }

    /// The state file on a disk whose power is cut at its `ops`-th operation
    /// (`--chaos-power-cut`, see [`super::disk::PowerCut`]).
    pub fn power_cut(dir: &Path, run: &str, robot: u32, ops: u64) -> anyhow::Result<StateFile> {
        let path = Self::on(Arc::new(OsDisk { no_sync: false }), dir, run, robot).path;
        let disk = super::disk::PowerCut::new(ops, &[&path]);
        Self::with_disk(Arc::new(disk), dir, run, robot)
    }

    /// The state file on `disk`: its folder `<dir>/<run>` is created on the machine's disk.
    pub fn with_disk(
        disk: Arc<dyn Disk>,
        dir: &Path,
        run: &str,
        robot: u32,
    ) -> anyhow::Result<StateFile> {
        let f = Self::on(disk, dir, run, robot);
        std::fs::create_dir_all(&f.dir)
            .map_err(|e| anyhow::anyhow!("cannot create state dir {}: {e}", f.dir.display()))?;
        Ok(f)
    }

    /// The state file on `disk`, its folder taken as there.
    pub fn on(disk: Arc<dyn Disk>, dir: &Path, run: &str, robot: u32) -> StateFile {
        // Run names are [A-Za-z0-9_.-]+; "." and ".." must not climb out of the folder.
        let dir = dir.join(if run.starts_with('.') {
            format!("_{run}")
        } else {
            run.to_string()
        });
        StateFile {
            path: dir.join(format!("robot-{robot}.records")),
            tmp: dir.join(format!(".robot-{robot}.records.tmp")),
            dir,
            disk,
        }
    }

    /// The records saved by an earlier run of this robot. A missing file is an empty memory; a
    /// damaged one is set aside (kept for inspection) and logged, never a failure to start.
    pub fn load(&self) -> Vec<Record> {
        let bytes = match self.disk.read(&self.path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Vec::new(),
            Err(e) => {
                tracing::warn!(path = %self.path.display(), error = %e, "cannot read the state file; starting empty");
                return Vec::new();
            }
        };
        match protocol::decode::<Vec<Record>>(&bytes) {
            Ok(records) => records,
            Err(e) => {
                let ms = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_millis());
                let aside = self.path.with_extension(format!("records.corrupt-{ms}"));
                let moved = self
                    .disk
                    .rename(&self.path, &aside)
                    .and_then(|()| self.disk.sync_dir(&self.dir));
                tracing::warn!(
                    path = %self.path.display(),
                    set_aside = %aside.display(),
                    moved = moved.is_ok(),
                    error = %e,
                    "the state file is damaged: set aside, starting from what the swarm gossips"
                );
                Vec::new()
            }
        }
    }

    /// Write the table durably: a crash or power loss leaves the old file or the new one. On
    /// failure (a full disk) the old file stays and the half-written temp file is removed, to
    /// give the space back; the caller saves again later.
    pub fn save(&self, records: &[Record]) -> std::io::Result<()> {
        let written = self.write_durably(records);
        if written.is_err() {
            let _ = self.disk.remove(&self.tmp);
        }
        written
    }

    fn write_durably(&self, records: &[Record]) -> std::io::Result<()> {
        let bytes = protocol::encode(&records.to_vec());
        self.disk.write_file(&self.tmp, &bytes)?;
        self.disk.sync_file(&self.tmp)?;
        self.disk.rename(&self.tmp, &self.path)?;
        self.disk.sync_dir(&self.dir)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// `--bench-state-file N`: the median and p99 save time with fsync of file and folder, and without
/// (the same writes, temp file and rename), in microseconds, and their ratio.
pub fn bench(dir: &Path, n: u32) -> anyhow::Result<String> {
    anyhow::ensure!(n > 0, "--bench-state-file needs at least one save");
    let records: Vec<Record> = (0..4u16)
        .map(|i| Record {
            person: protocol::PersonId(format!("person-{i}")),
            location: protocol::LocationId(i),
            seen_at: protocol::SimTime(1000 + u64::from(i)),
            seen_by: protocol::RobotId(0),
            signature: None,
        })
        .collect();
    let run = format!("bench-{}", std::process::id());
    let mut result = serde_json::json!({ "saves": n, "records": records.len() });
    for (name, no_sync) in [("fsync", false), ("no_fsync", true)] {
        let f = StateFile::with_disk(Arc::new(OsDisk { no_sync }), dir, &run, 0)?;
        let mut us: Vec<f64> = (0..n)
            .map(|_| {
                let t = std::time::Instant::now();
                f.save(&records).map(|()| t.elapsed().as_secs_f64() * 1e6)
            })
            .collect::<std::io::Result<_>>()
            .map_err(|e| anyhow::anyhow!("cannot save in {}: {e}", dir.display()))?;
        us.sort_by(f64::total_cmp);
        result[format!("{name}_us_p50")] = us[us.len() / 2].into();
        result[format!("{name}_us_p99")] = us[(us.len() * 99 / 100).min(us.len() - 1)].into();
    }
    result["fsync_cost_ratio_p50"] = (result["fsync_us_p50"].as_f64().unwrap_or(0.0)
        / result["no_fsync_us_p50"].as_f64().unwrap_or(1.0))
    .into();
    let _ = std::fs::remove_dir_all(dir.join(&run));
    Ok(result.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{LocationId, RobotId, SimTime};

    #[test]
    fn survives_a_restart_is_scoped_to_the_run_and_sets_a_damaged_file_aside() {
        let dir = std::env::temp_dir().join(format!("swarm-state-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let rec = Record {
            person: "alice".into(),
            location: LocationId(2),
            seen_at: SimTime(1234),
            seen_by: RobotId(3),
            signature: None,
        };
        let f = StateFile::new(&dir, "run-a", 3).unwrap();
        assert!(f.load().is_empty());
        f.save(std::slice::from_ref(&rec)).unwrap();
        assert_eq!(StateFile::new(&dir, "run-a", 3).unwrap().load(), vec![rec]);
        assert!(
            StateFile::new(&dir, "run-b", 3).unwrap().load().is_empty(),
            "another run does not reload this run's records"
        );
        // Truncated: set aside, not silently emptied.
        let path = dir.join("run-a").join("robot-3.records");
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        assert!(f.load().is_empty());
        assert!(!path.exists(), "the damaged file is moved away");
        let aside: Vec<_> = std::fs::read_dir(dir.join("run-a"))
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains(".corrupt-"))
            .collect();
        assert_eq!(aside.len(), 1, "kept for inspection");
        assert_eq!(
            std::fs::read(aside[0].path()).unwrap(),
            &bytes[..bytes.len() / 2]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn table(n: u64) -> Vec<Record> {
        (0..n)
            .map(|i| Record {
                person: protocol::PersonId(format!("person-{i}")),
                location: LocationId(i as u16 % 4),
                seen_at: SimTime(1000 * n + i),
                seen_by: RobotId(1),
                signature: None,
            })
            .collect()
    }

    type Save = fn(&StateFile, &[Record]) -> std::io::Result<()>;

    /// Cut the power at every operation of two saves over a durable first table (the cutting
    /// operation, if a write, leaves half its bytes): what comes back must be a table some save
    /// was given, and none older than the last save that returned. The failures found.
    fn power_loss_failures(save: Save) -> Vec<String> {
        let mut failures = Vec::new();
        for cut in 0.. {
            let disk = Arc::new(super::super::disk::sim::SimDisk::default());
            let f = StateFile::on(disk.clone(), Path::new("/sim"), "run", 1);
            let (t1, t2, t3) = (table(3), table(5), table(7));
            save(&f, &t1).unwrap();
            disk.cut_after(Some(cut));
            let r2 = save(&f, &t2).is_ok();
            let r3 = r2 && save(&f, &t3).is_ok();
            disk.power_loss();
            let got = f.load();
            let allowed: Vec<&Vec<Record>> = match (r2, r3) {
                (true, true) => vec![&t3],
                (true, false) => vec![&t2, &t3],
                _ => vec![&t1, &t2],
            };
            if !allowed.contains(&&got) {
                failures.push(format!(
                    "power lost at operation {cut}: came back with {} records (saves returned: {r2} {r3})",
                    got.len()
                ));
            }
            if r3 {
                return failures;
            }
        }
        unreachable!()
    }

    #[test]
    fn power_loss_at_any_point_of_a_save_leaves_the_old_table_or_the_new() {
        let real: Save = |f, r| f.save(r);
        assert_eq!(power_loss_failures(real), Vec::<String>::new());
    }

    #[test]
    fn power_loss_check_catches_writers_that_skip_a_step() {
        // In place, no temp file: a torn write leaves half a table, set aside, so empty.
        let in_place: Save = |f, r| {
            f.disk.write_file(&f.path, &protocol::encode(&r.to_vec()))?;
            f.disk.sync_file(&f.path)
        };
        // Renamed but the folder never synced: a save that returned can come back undone.
        let no_dir_sync: Save = |f, r| {
            f.disk.write_file(&f.tmp, &protocol::encode(&r.to_vec()))?;
            f.disk.sync_file(&f.tmp)?;
            f.disk.rename(&f.tmp, &f.path)
        };
        // The file never synced: its name survives, its contents do not.
        let no_file_sync: Save = |f, r| {
            f.disk.write_file(&f.tmp, &protocol::encode(&r.to_vec()))?;
            f.disk.rename(&f.tmp, &f.path)?;
            f.disk.sync_dir(&f.dir)
        };
        for (name, save) in [
            ("in place", in_place),
            ("no folder fsync", no_dir_sync),
            ("no file fsync", no_file_sync),
        ] {
            assert!(
                !power_loss_failures(save).is_empty(),
                "the power-loss check misses a writer with {name}"
            );
        }
    }
}
