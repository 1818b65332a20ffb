//! Every flag says what it does: a check over a clap command and all its subcommands, so a flag
//! added without a doc comment fails its crate's tests instead of reaching `--help` blank.

/// The flags (and positional arguments) of `cmd` and its subcommands that have no help text,
/// as `"swarm up --env"`. clap's own `--help` and `--version` are not counted.
pub fn undocumented(cmd: &clap::Command) -> Vec<String> {
    let mut out = Vec::new();
    walk(cmd, cmd.get_name(), &mut out);
    out
}

/// The same for a flags struct: [`undocumented`] over `T`'s flags alone.
pub fn undocumented_args<T: clap::Args>() -> Vec<String> {
    undocumented(&T::augment_args(clap::Command::new("flags")))
}

fn walk(cmd: &clap::Command, path: &str, out: &mut Vec<String>) {
    for arg in cmd.get_arguments() {
        let id = arg.get_id().as_str();
        if matches!(id, "help" | "version") || arg.is_hide_set() {
            continue;
        }
        let blank = arg
            .get_help()
            .is_none_or(|h| h.to_string().trim().is_empty());
        if blank {
            let name = arg
                .get_long()
                .map(|l| format!("--{l}"))
                .unwrap_or_else(|| format!("<{id}>"));
            out.push(format!("{path} {name}"));
        }
    }
    for sub in cmd.get_subcommands() {
        if sub.get_name() == "help" {
            continue;
        }
        if sub.get_about().is_none() && !sub.is_hide_set() {
            out.push(format!("{path} {} (the command itself)", sub.get_name()));
        }
        walk(sub, &format!("{path} {}", sub.get_name()), out);
    }
}

#[cfg(test)]
mod tests {
    use clap::{CommandFactory, Parser};

    /// Documented, except `--blank`.
    #[derive(Parser)]
    struct Probe {
        /// Said.
        #[arg(long)]
        said: bool,
        #[arg(long)]
        blank: bool,
    }

    #[test]
    fn a_flag_without_help_is_named() {
        assert_eq!(
            super::undocumented(&Probe::command()),
            ["swarm-args --blank"]
        );
        assert_eq!(
            super::undocumented_args::<crate::SwarmArgs>(),
            Vec::<String>::new()
        );
        assert_eq!(
            super::undocumented_args::<crate::ZenohArgs>(),
            Vec::<String>::new()
        );
    }
}
