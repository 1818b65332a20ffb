//! The secure three-host swarm's certificates, handed out as its operator would: one CA made
//! on the operator's machine (`swarm certs --host` with every host's address), and each host
//! given only the folders of the identities it runs (its router, its robots, the world on the
//! world's host), never the CA's key. The sabotage `foreign-ca` gives one host the folders of
//! a swarm made by another CA: the mesh must refuse it.

use std::path::{Path, PathBuf};
use swarm_supervise::secure::{identities, make_certs, DEFAULT_DAYS};

pub(super) struct HostCerts {
    /// Each host's certificate folder (what its compose file's `secure` names).
    pub per_host: Vec<PathBuf>,
    /// The folder of the harness's observer (`observer`, of the swarm's CA).
    pub observer: PathBuf,
}

/// Make the swarm's CA and certificates under `dir` for routers reached at `addresses`, and
/// give host `k` the folders of `needed[k]`; host `foreign` (if any) gets another CA's.
pub(super) fn hand_out(
    dir: &Path,
    addresses: &[String],
    robots: usize,
    needed: &[Vec<String>],
    foreign: Option<usize>,
) -> anyhow::Result<HostCerts> {
    let (swarm, stranger) = (dir.join("operator"), dir.join("stranger"));
    make_certs(&swarm, &identities(robots), addresses, DEFAULT_DAYS)?;
    if foreign.is_some() {
        make_certs(&stranger, &identities(robots), addresses, DEFAULT_DAYS)?;
    }
    let mut per_host = Vec::new();
    for (k, names) in needed.iter().enumerate() {
        let from = if foreign == Some(k) {
            &stranger
        } else {
            &swarm
        };
        let to = dir.join(format!("host-{k}-certs"));
        for name in names {
            copy_folder(&from.join(name), &to.join(name))?;
        }
        per_host.push(to);
    }
    Ok(HostCerts {
        per_host,
        observer: swarm.join("observer"),
    })
}

/// A flat folder's files, modes kept (keys stay 0600).
fn copy_folder(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from)? {
        let path = entry?.path();
        if path.is_file() {
            std::fs::copy(&path, to.join(path.file_name().expect("a file")))?;
        }
    }
    Ok(())
}
