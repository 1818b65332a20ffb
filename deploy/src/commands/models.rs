//! `swarm models fetch`.

/// `swarm models fetch`: provision, then check the real pipeline's outcomes on the default pool
/// against the copy embedded in the binary (what `swarm experiment` runs on).
pub fn fetch() -> anyhow::Result<()> {
    let paths = face_service::ModelPaths::new(None);
    let summary = face_service::provision::provision(&paths)?;
    println!(
        "models and image pool ready in {}\n{summary}",
        paths.dir.display()
    );
    let check = crate::provisioning::check_embedded_outcomes()?;
    if check.agrees() {
        println!(
            "the recorded outcomes agree with the embedded copy ({} frames; {} of them borderline \
             here, {} with other JPEG bytes)",
            check.frames,
            check.borderline.len(),
            check.other_bytes.len()
        );
    } else {
        eprintln!(
            "warning: the recorded outcomes differ from the embedded copy: {} frames missing, {} \
             frames named other people ({} of them borderline) of {}; in-process runs use the \
             embedded copy, or these with --pool {}",
            check.missing.len(),
            check.other_identities.len(),
            check.borderline.len(),
            check.frames,
            swarm_files::default_pool_dir().display()
        );
    }
    Ok(())
}
