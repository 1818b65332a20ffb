//! Folders of face photos, `<person>/*.jpg`, as users and the development data lay them out.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone)]
pub struct PersonPhotos {
    pub name: String,
    pub photos: Vec<PathBuf>,
}

fn is_jpeg(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("jpg") || e.eq_ignore_ascii_case("jpeg"))
}

/// People sorted by name, photos sorted by file name.
pub fn list_people(dir: &Path) -> Result<Vec<PersonPhotos>> {
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read the photo folder {}", dir.display()))?;
    let mut people = Vec::new();
    for e in entries {
        let e = e?;
        if !e.file_type()?.is_dir() {
            continue;
        }
        let mut photos: Vec<PathBuf> = std::fs::read_dir(e.path())?
            .filter_map(|f| f.ok().map(|f| f.path()))
            .filter(|p| is_jpeg(p))
            .collect();
        photos.sort();
        if !photos.is_empty() {
            people.push(PersonPhotos {
                name: e.file_name().to_string_lossy().into_owned(),
                photos,
            });
        }
    }
    people.sort_by(|a, b| a.name.cmp(&b.name));
    if people.is_empty() {
        bail!("{} holds no <person>/*.jpg folders", dir.display());
    }
    Ok(people)
}

/// When the gallery and the probes come from one folder: each person's first `enrol` photos
/// enrol, the rest probe.
pub fn split(people: Vec<PersonPhotos>, enrol: usize) -> (Vec<PersonPhotos>, Vec<PersonPhotos>) {
    let mut g = Vec::new();
    let mut p = Vec::new();
    for person in people {
        let k = enrol.min(person.photos.len().saturating_sub(1)).max(1);
        let (a, b) = person.photos.split_at(k.min(person.photos.len()));
        g.push(PersonPhotos {
            name: person.name.clone(),
            photos: a.to_vec(),
        });
        if !b.is_empty() {
            p.push(PersonPhotos {
                name: person.name,
                photos: b.to_vec(),
            });
        }
    }
    (g, p)
}
