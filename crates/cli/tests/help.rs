//! The help the binary prints: plain text (no rustdoc link syntax), every optional value
//! states its default, and the defaults `evolve --help` states are the configuration's.

/// Every (sub)command, with its path.
fn commands() -> Vec<(String, clap::Command)> {
    let mut out = Vec::new();
    let mut todo = vec![(String::from("generalist"), generalist_cli::command())];
    while let Some((path, cmd)) = todo.pop() {
        for sub in cmd.get_subcommands() {
            todo.push((format!("{path} {}", sub.get_name()), sub.clone()));
        }
        out.push((path, cmd));
    }
    out
}

fn help(arg: &clap::Arg) -> String {
    arg.get_long_help()
        .or(arg.get_help())
        .map(|h| h.to_string())
        .unwrap_or_default()
}

/// Flags whose absence means "not done" (no default to state), by command.
const OPT_IN: &[(&str, &str)] = &[
    ("evolve", "config_file"),
    ("evolve", "stop_after"),
    ("rollout", "controller"),
    ("rollout", "trace"),
    ("render", "controller"),
    ("render", "out"),
    ("render", "frames"),
    ("report", "compare"),
    ("plan", "config_file"),
    ("plan", "variant"),
    ("run", "index"),
    ("run", "shard"),
    ("slurm", "sbatch_arg"),
    ("slurm", "report_sbatch_arg"),
    ("slurm", "setup"),
    ("evolve", "bodies"),
    ("evolve", "lattice"),
    ("evolve", "sample"),
    ("evaluate", "bodies"),
    ("evaluate", "lattice"),
    ("evaluate", "sample"),
    ("grid", "bodies"),
    ("grid", "lattice"),
    ("grid", "sample"),
    ("plan", "bodies"),
    ("plan", "lattice"),
    ("plan", "sample"),
    ("plan", "eval_bodies"),
    ("plan", "learn"),
];

#[test]
fn help_has_no_rustdoc_syntax() {
    for (path, cmd) in commands() {
        let mut texts = vec![cmd.get_about().map(|a| a.to_string()).unwrap_or_default()];
        for arg in cmd.get_arguments() {
            texts.push(help(arg));
            for v in arg.get_possible_values() {
                texts.push(v.get_help().map(|h| h.to_string()).unwrap_or_default());
            }
        }
        for t in texts {
            assert!(
                !t.contains("[`") && !t.contains("`]"),
                "`{path} --help` shows rustdoc link syntax: {t}"
            );
        }
    }
}

#[test]
fn every_optional_value_states_its_default() {
    let mut silent = Vec::new();
    for (path, cmd) in commands() {
        let name = cmd.get_name().to_string();
        for arg in cmd.get_arguments() {
            let id = arg.get_id().as_str();
            let optional_value = arg.get_action().takes_values()
                && !arg.is_required_set()
                && !arg.is_positional()
                && arg.get_default_values().is_empty();
            if !optional_value || OPT_IN.contains(&(name.as_str(), id)) {
                continue;
            }
            let h = help(arg);
            if !h.contains("[default: ") && !h.contains("(required unless") {
                silent.push(format!("`{path} --{id}`: {h}"));
            }
        }
    }
    assert!(
        silent.is_empty(),
        "these do not state their default (\"[default: ...]\" in the help, or list them \
         in OPT_IN when absent means \"not done\"):\n{}",
        silent.join("\n")
    );
}

/// `evolve --help`'s stated default of `--flag`.
fn stated(flag: &str) -> String {
    let cmd = generalist_cli::command();
    let evolve = cmd.find_subcommand("evolve").unwrap();
    let arg = evolve
        .get_arguments()
        .find(|a| a.get_long() == Some(flag))
        .unwrap();
    let h = help(arg).replace('\n', " ");
    let at = h.find("[default: ").unwrap() + "[default: ".len();
    h[at..]
        .split([']', ',', ';'])
        .next()
        .unwrap()
        .trim()
        .to_string()
}

#[test]
fn evolve_states_the_defaults_the_configuration_has() {
    let cfg = experiment::ExperimentConfig::for_task(registry::CARTPOLE);
    let r = &cfg.run;
    assert_eq!(stated("set-size"), cfg.set_size.to_string());
    assert_eq!(stated("schedule"), r.schedule.name());
    assert_eq!(stated("algo"), r.algo.name());
    assert_eq!(stated("generations"), r.generations.to_string());
    assert_eq!(stated("seed"), r.seed.to_string());
    assert_eq!(stated("max-evaluations"), "none");
    assert!(r.max_evaluations.is_none());
    fn name<T: clap::ValueEnum>(t: T) -> String {
        t.to_possible_value().unwrap().get_name().to_string()
    }
    assert_eq!(stated("grid"), name(cfg.grid));
    assert_eq!(stated("network"), name(cfg.network));
    assert_eq!(stated("reset"), name(cfg.reset));
    assert_eq!(stated("split"), name(r.split));
    assert_eq!(stated("replace"), name(r.replace));
    assert_eq!(stated("branch-gate"), name(r.branch_gate));
    assert_eq!(stated("single-stagnation"), name(r.single_stagnation));
    assert_eq!(stated("incremental-order"), name(r.incremental_order));
    assert_eq!(stated("walk-neighbourhood"), name(r.walk_neighbourhood));
    assert_eq!(r.patience, evo::Patience::RemainingBudget(0.06));
    assert_eq!(
        stated("patience"),
        "⌈6 % of the budget left when a cluster starts⌉"
    );
}
