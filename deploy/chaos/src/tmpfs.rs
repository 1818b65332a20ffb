//! A size-limited tmpfs, for a disk that fills up. Needs root; unmounted on drop.

use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::Command;

pub struct Tmpfs {
    pub path: PathBuf,
}

impl Tmpfs {
    pub fn mount(path: &Path, bytes: u64) -> anyhow::Result<Tmpfs> {
        std::fs::create_dir_all(path)?;
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}"), "tmpfs"])
            .arg(path)
            .output()
            .context("cannot run mount")?;
        anyhow::ensure!(
            out.status.success(),
            "cannot mount a tmpfs on {}: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
        Ok(Tmpfs {
            path: path.to_path_buf(),
        })
    }

    /// Write a filler file until the disk refuses: ENOSPC for every write after this.
    pub fn fill(&self) -> anyhow::Result<PathBuf> {
        use std::io::Write;
        let filler = self.path.join("filler");
        let mut f = std::fs::File::create(&filler)?;
        let block = vec![0u8; 4096];
        while f.write_all(&block).is_ok() {}
        // Whatever partial block fits.
        while f.write_all(&[0u8]).is_ok() {}
        Ok(filler)
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.path).output();
        let _ = std::fs::remove_dir(&self.path);
    }
}
