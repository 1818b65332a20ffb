//! `swarm cluster`: a sweep's shards as a Kubernetes Indexed Job or a Slurm job array, running
//! the Docker image (`deploy/Dockerfile`), each task `swarm <sweep> --shard I/N` into one shared
//! folder, then `--merge` of that folder. The files in `deploy/cluster/` are this module's output
//! for `swarm calibrate` over 10 shards (a test keeps them so and checks their structure).

/// What every shard runs: the sweep command and its flags (default `calibrate`).
fn sweep_words(sweep: &[String]) -> String {
    sweep.join(" ")
}

/// The Indexed Job (one pod per shard, `JOB_COMPLETION_INDEX` = I) and the claim the shards and
/// the merge share.
pub fn kubernetes_job(shards: usize, image: &str, sweep: &[String]) -> String {
    let words = sweep_words(sweep);
    format!(
        "# Written by `swarm cluster --shards {shards} --image {image} -- {words}`.\n\
         # Every pod runs one slice of the grid into the shared claim; when all have completed,\n\
         #   kubectl wait --for=condition=complete job/swarm-sweep --timeout=24h\n\
         #   kubectl apply -f deploy/cluster/sweep-merge.yaml\n\
         # joins them into /out/sweep (the same files as the sweep on one machine).\n\
         apiVersion: v1\n\
         kind: PersistentVolumeClaim\n\
         metadata:\n  name: swarm-sweep-out\n\
         spec:\n  accessModes: [\"ReadWriteMany\"]\n  resources:\n    requests:\n      storage: 1Gi\n\
         ---\n\
         apiVersion: batch/v1\n\
         kind: Job\n\
         metadata:\n  name: swarm-sweep\n\
         spec:\n  completionMode: Indexed\n  completions: {shards}\n  parallelism: {shards}\n  backoffLimit: 6\n\
         \x20 template:\n    spec:\n      restartPolicy: Never\n      containers:\n\
         \x20       - name: shard\n          image: {image}\n\
         \x20         command: [\"sh\", \"-c\", \"exec swarm {words} --shard \\\"$JOB_COMPLETION_INDEX/{shards}\\\" --out /out/shards\"]\n\
         \x20         resources:\n            requests:\n              cpu: \"2\"\n              memory: 1Gi\n\
         \x20         volumeMounts:\n            - name: out\n              mountPath: /out\n\
         \x20     volumes:\n        - name: out\n          persistentVolumeClaim:\n            claimName: swarm-sweep-out\n"
    )
}

/// The merge, once every shard has completed.
pub fn kubernetes_merge(shards: usize, image: &str, sweep: &[String]) -> String {
    let words = sweep_words(sweep);
    format!(
        "# Written by `swarm cluster --shards {shards} --image {image} -- {words}`.\n\
         # Joins the shards of job/swarm-sweep in the shared claim into /out/sweep.\n\
         apiVersion: batch/v1\n\
         kind: Job\n\
         metadata:\n  name: swarm-sweep-merge\n\
         spec:\n  backoffLimit: 1\n\
         \x20 template:\n    spec:\n      restartPolicy: Never\n      containers:\n\
         \x20       - name: merge\n          image: {image}\n\
         \x20         command: [\"swarm\", {merge_words}\"--merge\", \"/out/shards\", \"--out\", \"/out/sweep\"]\n\
         \x20         volumeMounts:\n            - name: out\n              mountPath: /out\n\
         \x20     volumes:\n        - name: out\n          persistentVolumeClaim:\n            claimName: swarm-sweep-out\n",
        merge_words = sweep
            .first()
            .map_or(String::new(), |c| format!("\"{c}\", "))
    )
}

/// How a Slurm task runs `swarm`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Runner<'a> {
    /// Through Apptainer, from the Docker image (`$SWARM_SIF`, else `swarm.sif`).
    Apptainer(&'a str),
    /// The binary on the node (`$SWARM_BIN`, else `swarm` on PATH).
    Local,
}

impl Runner<'_> {
    /// The words that start `swarm` in a task.
    fn swarm(self) -> &'static str {
        match self {
            Runner::Apptainer(_) => "apptainer exec \"${SWARM_SIF:-swarm.sif}\" swarm",
            Runner::Local => "\"${SWARM_BIN:-swarm}\"",
        }
    }
    fn flags(self) -> String {
        match self {
            Runner::Apptainer(image) => format!("--image {image}"),
            Runner::Local => "--runner local".into(),
        }
    }
    fn build_step(self) -> String {
        match self {
            Runner::Apptainer(image) => {
                format!("#   apptainer build swarm.sif docker-daemon://{image}\n")
            }
            Runner::Local => String::new(),
        }
    }
}

/// The Slurm array (task I = `SLURM_ARRAY_TASK_ID`): one slice of the grid per task.
pub fn slurm_array(shards: usize, runner: Runner, sweep: &[String]) -> String {
    let words = sweep_words(sweep);
    format!(
        "#!/usr/bin/env bash\n\
         # Written by `swarm cluster --shards {shards} {flags} -- {words}`.\n\
         # One array task per slice of the grid, all into out/shards; then the merge, which runs\n\
         # whatever the tasks did and names any shard that failed (afterok would leave it pending):\n\
         {build}\
         #   mkdir -p out/shards && job=$(sbatch --parsable sweep-array.sh)\n\
         #   sbatch --dependency=afterany:$job sweep-merge.sh\n\
         #SBATCH --job-name=swarm-sweep\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task=2\n\
         #SBATCH --mem=1G\n\
         #SBATCH --time=02:00:00\n\
         #SBATCH --output=out/shards/%a.log\n\
         set -euo pipefail\n\
         mkdir -p out/shards\n\
         exec {swarm} {words} --shard \"$SLURM_ARRAY_TASK_ID/{shards}\" --out out/shards\n",
        flags = runner.flags(),
        build = runner.build_step(),
        swarm = runner.swarm(),
        last = shards.saturating_sub(1),
    )
}

/// The Slurm merge job, after the array (`--dependency=afterany`): the shards in out/shards
/// joined into out/sweep, or a failure naming the missing ones.
pub fn slurm_merge(shards: usize, runner: Runner, sweep: &[String]) -> String {
    let words = sweep_words(sweep);
    let command = sweep.first().map_or("sweep", String::as_str);
    format!(
        "#!/usr/bin/env bash\n\
         # Written by `swarm cluster --shards {shards} {flags} -- {words}`.\n\
         # Submit after sweep-array.sh: sbatch --dependency=afterany:$job sweep-merge.sh\n\
         #SBATCH --job-name=swarm-sweep-merge\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --mem=1G\n\
         #SBATCH --time=00:30:00\n\
         #SBATCH --output=out/merge.log\n\
         set -euo pipefail\n\
         exec {swarm} {command} --merge out/shards --out out/sweep\n",
        flags = runner.flags(),
        swarm = runner.swarm(),
    )
}

/// The files of `deploy/cluster/` as (name, text).
pub fn files(
    shards: usize,
    image: &str,
    runner: Runner,
    sweep: &[String],
) -> Vec<(&'static str, String)> {
    vec![
        ("sweep-job.yaml", kubernetes_job(shards, image, sweep)),
        ("sweep-merge.yaml", kubernetes_merge(shards, image, sweep)),
        ("sweep-array.sh", slurm_array(shards, runner, sweep)),
        ("sweep-merge.sh", slurm_merge(shards, runner, sweep)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calibrate() -> Vec<(&'static str, String)> {
        let image = "swarm:latest";
        files(
            10,
            image,
            Runner::Apptainer(image),
            &["calibrate".to_string()],
        )
    }

    #[test]
    fn the_checked_in_cluster_files_are_the_generators() {
        let checked_in = [
            include_str!("../../cluster/sweep-job.yaml"),
            include_str!("../../cluster/sweep-merge.yaml"),
            include_str!("../../cluster/sweep-array.sh"),
            include_str!("../../cluster/sweep-merge.sh"),
        ];
        for ((name, text), file) in calibrate().iter().zip(checked_in) {
            assert_eq!(
                text, file,
                "deploy/cluster/{name} is stale: run `swarm cluster --out deploy/cluster`"
            );
        }
    }

    /// What Kubernetes needs of an Indexed Job whose pods share a claim, checked field by field
    /// (no cluster, no kubectl).
    #[test]
    fn the_kubernetes_manifests_are_an_indexed_job_over_a_shared_claim() {
        use serde_yaml::Value;
        let files = calibrate();
        let docs: Vec<Value> = serde_yaml::Deserializer::from_str(&files[0].1)
            .map(|d| Value::deserialize(d).unwrap())
            .collect();
        use serde::Deserialize;
        assert_eq!(docs.len(), 2);
        assert_eq!(docs[0]["kind"], "PersistentVolumeClaim");
        let claim = docs[0]["metadata"]["name"].as_str().unwrap();
        let job = &docs[1];
        assert_eq!(
            (job["apiVersion"].as_str(), job["kind"].as_str()),
            (Some("batch/v1"), Some("Job"))
        );
        let spec = &job["spec"];
        assert_eq!(spec["completionMode"], "Indexed");
        assert_eq!(spec["completions"].as_u64(), Some(10));
        let pod = &spec["template"]["spec"];
        assert!(["Never", "OnFailure"].contains(&pod["restartPolicy"].as_str().unwrap()));
        let c = &pod["containers"][0];
        assert_eq!(c["image"], "swarm:latest");
        let command: Vec<&str> = c["command"]
            .as_sequence()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap())
            .collect();
        assert!(
            command[2].contains("swarm calibrate --shard \"$JOB_COMPLETION_INDEX/10\""),
            "{command:?}"
        );
        assert_eq!(c["volumeMounts"][0]["mountPath"], "/out");
        assert_eq!(
            pod["volumes"][0]["persistentVolumeClaim"]["claimName"].as_str(),
            Some(claim)
        );
        let merge: Value = serde_yaml::from_str(&files[1].1).unwrap();
        let words: Vec<&str> = merge["spec"]["template"]["spec"]["containers"][0]["command"]
            .as_sequence()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap())
            .collect();
        assert_eq!(
            words,
            [
                "swarm",
                "calibrate",
                "--merge",
                "/out/shards",
                "--out",
                "/out/sweep"
            ]
        );
    }

    #[test]
    fn the_slurm_scripts_are_bash_an_array_of_the_shards_and_its_merge() {
        let sweep = ["calibrate".to_string()];
        let local = slurm_array(10, Runner::Local, &sweep);
        let files = calibrate();
        let (array, merge) = (&files[2].1, &files[3].1);
        assert!(array.contains("#SBATCH --array=0-9\n"));
        assert!(array.contains("--shard \"$SLURM_ARRAY_TASK_ID/10\""));
        assert!(array.contains("apptainer exec"));
        assert!(local.contains("exec \"${SWARM_BIN:-swarm}\" calibrate --shard"));
        assert!(!local.contains("apptainer"));
        assert!(merge.contains("calibrate --merge out/shards --out out/sweep"));
        for script in [array, merge, &local] {
            let path = std::env::temp_dir().join(format!("swarm-slurm-{}.sh", std::process::id()));
            std::fs::write(&path, script).unwrap();
            let ok = std::process::Command::new("bash")
                .arg("-n")
                .arg(&path)
                .status()
                .unwrap();
            let _ = std::fs::remove_file(&path);
            assert!(ok.success(), "bash -n refuses {script}");
        }
    }
}
