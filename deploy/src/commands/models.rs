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
            "the recorded outcomes agree with the embedded copy ({} frames)",
            check.frames
        );
    } else {
        eprintln!(
            "warning: the recorded outcomes differ from the embedded copy: {} frames differ, {} \
             frames named other people (of {}); in-process runs use the embedded copy, or these \
             with --pool {}",
            check.other_frames.len(),
            check.other_identities.len(),
            check.frames,
            swarm_files::default_pool_dir().display()
        );
    }
    Ok(())
}
