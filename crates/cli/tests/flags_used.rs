//! No `evolve` flag is accepted and ignored: every flag of `generalist evolve` (read from the
//! command tree, so a new flag fails this test until it says what it means) is run against
//! every body source — the paper's grid (`--set-size`), a CSV file (`--bodies`), a lattice
//! (`--lattice`) and a sample (`--sample`) — and every algorithm and schedule (the generalist
//! under `incremental`, `random`, `walk1` and `walk5`, the baseline), and is either used (the
//! run's configuration, or what the run did, is not what it is without the flag) or refused
//! with a message that says why. Configurations are resolved without evolving
//! ([`generalist_cli::evolve_config`], the path `evolve` takes); refusals and the flags that
//! control a run rather than configure it go through the command itself.
use std::path::Path;

use serde_json::Value;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    Grid,
    Csv,
    Lattice,
    Sample,
}

const SOURCES: [Source; 4] = [Source::Grid, Source::Csv, Source::Lattice, Source::Sample];

/// The run's algorithm and schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// The generalist under the default schedule, no flag given for either.
    Incremental,
    Random,
    Walk1,
    Walk5,
    /// `--algo baseline`, no schedule (it has none).
    Baseline,
}

const KINDS: [Kind; 5] = [
    Kind::Incremental,
    Kind::Random,
    Kind::Walk1,
    Kind::Walk5,
    Kind::Baseline,
];

impl Kind {
    /// The kind's own flags.
    fn args(self) -> Vec<String> {
        let v: &[&str] = match self {
            Kind::Incremental => &[],
            Kind::Random => &["--schedule", "random"],
            Kind::Walk1 => &["--schedule", "walk1"],
            Kind::Walk5 => &["--schedule", "walk5"],
            Kind::Baseline => &["--algo", "baseline"],
        };
        v.iter().map(|s| s.to_string()).collect()
    }
}

/// What a flag does on a source.
#[derive(Debug, PartialEq)]
enum Expect {
    /// Changes the run's configuration.
    Config,
    /// Controls the run, not its configuration: checked by what the run did.
    Control,
    /// Refused, the message saying this.
    Refused(&'static str),
    /// The flag that names this very source.
    Itself,
}

/// The source's own flags.
fn source_args(s: Source, csv: &Path) -> Vec<String> {
    let v: Vec<&str> = match s {
        Source::Grid => vec!["--set-size", "4"],
        Source::Csv => vec!["--bodies", csv.to_str().unwrap()],
        Source::Lattice => vec!["--lattice", "0.1:0.1:2,0.5:0.1:2"],
        Source::Sample => vec!["--sample", "4:1"],
    };
    v.into_iter().map(String::from).collect()
}

/// The value given to `flag` (none for a switch), and what it must do on `s` under `k`.
fn case(flag: &str, s: Source, k: Kind, csv: &Path) -> (Vec<String>, Expect) {
    use Expect::{Config, Control, Itself, Refused};
    use Source::{Csv, Grid, Lattice, Sample};
    let body = s != Grid;
    let baseline = k == Kind::Baseline;
    // Means nothing on the baseline, which has no schedule and never branches.
    const BASELINE: &str = "with --algo baseline it means nothing";
    let branching = if baseline { Refused(BASELINE) } else { Config };
    // The schedule flags: used under the schedules listed, refused under the others.
    let under = |used: &[Kind]| {
        if used.contains(&k) {
            Config
        } else if baseline {
            Refused(BASELINE)
        } else if used == [Kind::Incremental] {
            Refused("it means nothing: drop it, or use --schedule incremental")
        } else if k == Kind::Walk1 {
            // --walk-neighbourhood, of walk5 only.
            Refused("with --schedule walk1 it means nothing: moves of one step are the same")
        } else {
            Refused("which does not walk, it means nothing")
        }
    };
    let (value, expect): (&str, Expect) = match flag {
        "task" => ("cartpole", Control),
        "set-size" => (
            "9",
            if body {
                Refused("both say what the learning set is")
            } else {
                Itself
            },
        ),
        "schedule" => (
            "walk1",
            match k {
                Kind::Incremental => Config,
                Kind::Baseline => Refused(BASELINE),
                _ => Itself,
            },
        ),
        "algo" => (
            "baseline",
            match k {
                Kind::Incremental => Config,
                // The kind's own --schedule is then refused.
                Kind::Random | Kind::Walk1 | Kind::Walk5 => {
                    Refused("--schedule chooses the body the generalist trains on")
                }
                Kind::Baseline => Itself,
            },
        ),
        "generations" => ("3", Config),
        "max-evaluations" => ("40", Config),
        "seed" => ("7", Config),
        "grid" => (
            "paper",
            if body {
                Refused("uses no grid")
            } else {
                Config
            },
        ),
        "network" => ("paper", Config),
        "reset" => ("seeded", Config),
        "threshold" => ("100", Config),
        "no-threshold-stop" => ("", Config),
        "patience" => ("5", branching),
        "single-stagnation" => ("continue", branching),
        "split" => ("nonstrict", branching),
        "refresh-after-split" => ("", branching),
        "replace" => ("better-or-equal", Config),
        "branch-gate" => ("always", branching),
        "popsize" => ("9", Config),
        "stdev-init" => ("0.2", Config),
        // The learning set's refusals come first: they hold whatever the schedule.
        "incremental-order" => (
            "param1-fastest",
            match s {
                Grid | Lattice => under(&[Kind::Incremental]),
                Csv | Sample => Refused("have no axes"),
            },
        ),
        "walk-neighbourhood" => ("up-to", under(&[Kind::Walk5])),
        "graph-neighbours" => (
            "1",
            match s {
                Grid => Refused("walks on the grid"),
                Lattice => Refused("walks along its own axes"),
                Csv | Sample => under(&[Kind::Walk1, Kind::Walk5]),
            },
        ),
        "nearest" => ("grid", if body { Refused("give span") } else { Config }),
        "box2d" => ("debian", Refused("has no Box2D")),
        "bodies" | "lattice" | "sample" => {
            let own = matches!(
                (flag, s),
                ("bodies", Csv) | ("lattice", Lattice) | ("sample", Sample)
            );
            let value = match flag {
                "bodies" => csv.to_str().unwrap(),
                "lattice" => "0.1:0.1:3,0.5:0.1:1",
                _ => "3:2",
            };
            let expect = match s {
                _ if own => Itself,
                Grid => Refused("both say what the learning set is"),
                _ => Refused("give one of them"),
            };
            (value, expect)
        }
        "lattice-order" => (
            "pole_half_length,pole_mass",
            if s == Lattice {
                Config
            } else {
                Refused("orders the axes of a lattice")
            },
        ),
        "space" => (
            "paper",
            if body {
                Control
            } else {
                Refused("means nothing")
            },
        ),
        "out" | "resume" | "config" | "checkpoint-secs" | "stop-after" | "threads"
        | "log-every" | "quiet" => ("", Control),
        "help" | "version" => ("", Itself),
        other => panic!(
            "`generalist evolve --{other}` is new: say here what it means on each body source, \
             algorithm and schedule (used, or refused and why)"
        ),
    };
    let value = match flag {
        "checkpoint-secs" => "5",
        "stop-after" => "1",
        "threads" => "1",
        "log-every" => "5",
        _ => value,
    };
    let v = if value.is_empty() {
        vec![]
    } else {
        vec![value.to_string()]
    };
    (v, expect)
}

fn run(args: &[String]) -> Result<generalist_cli::Exit, String> {
    let mut full = vec!["generalist".to_string(), "evolve".to_string()];
    full.extend_from_slice(args);
    generalist_cli::run(full).map_err(|e| format!("{e:#}"))
}

/// The configuration `evolve ARGS` would start, without evolving.
fn resolved(args: &[String]) -> Result<Value, String> {
    let mut full = vec!["generalist".to_string(), "evolve".to_string()];
    full.extend_from_slice(args);
    let cfg = generalist_cli::evolve_config(full).map_err(|e| format!("{e:#}"))?;
    Ok(serde_json::to_value(&cfg).unwrap())
}

fn config(run: &Path) -> Value {
    let m: Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("manifest.json")).unwrap()).unwrap();
    m["config"].clone()
}

/// The bodies trained on, generation by generation (`generations.csv`'s cell columns).
fn trained_on(run: &Path) -> Vec<String> {
    std::fs::read_to_string(run.join("generations.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(2).take(2).collect::<Vec<_>>().join(","))
        .collect()
}

fn status(run: &Path) -> String {
    let m: Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("manifest.json")).unwrap()).unwrap();
    m["status"].as_str().unwrap_or_default().to_string()
}

#[test]
fn every_evolve_flag_is_used_or_refused_on_every_body_source_algorithm_and_schedule() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("four.csv");
    std::fs::write(
        &csv,
        "pole_mass,pole_half_length\n0.1,0.5\n0.2,0.5\n0.1,0.6\n0.2,0.6\n",
    )
    .unwrap();
    let conf = tmp.path().join("config.json");
    std::fs::write(&conf, r#"{"task": "cartpole", "run": {"popsize": 11}}"#).unwrap();
    let mut evolve = generalist_cli::command();
    evolve.build();
    let evolve = evolve.find_subcommand("evolve").unwrap().clone();
    let flags: Vec<String> = evolve
        .get_arguments()
        .filter_map(|a| a.get_long().map(String::from))
        .collect();
    assert!(flags.len() > 30, "{flags:?}");
    let (mut n, mut itself, mut refused) = (0, 0, 0);
    for s in SOURCES {
        for k in KINDS {
            let base = |flag: &str, out: &Path| -> Vec<String> {
                let mut a: Vec<String> = vec!["--task".into(), "cartpole".into()];
                if flag != "generations" {
                    a.extend(["--generations".into(), "2".into()]);
                }
                a.extend(source_args(s, &csv));
                a.extend(k.args());
                a.extend(["--out".into(), out.display().to_string()]);
                a
            };
            let plain = tmp.path().join(format!("{s:?}-{k:?}-plain"));
            let plain_config =
                resolved(&base("", &plain)).unwrap_or_else(|e| panic!("{s:?} {k:?}: {e}"));
            if k == Kind::Incremental {
                // What is resolved without evolving is what a run records.
                run(&base("", &plain)).unwrap_or_else(|e| panic!("{s:?}: {e}"));
                assert_eq!(config(&plain), plain_config, "{s:?}");
                // Every run's manifest names its nearest-body rule: physical on the grid,
                // span on a body set.
                let m: Value = serde_json::from_str(
                    &std::fs::read_to_string(plain.join("manifest.json")).unwrap(),
                )
                .unwrap();
                let rule = if s == Source::Grid {
                    "physical"
                } else {
                    "span"
                };
                assert_eq!(m["nearest"], rule, "{s:?}");
            }
            for flag in &flags {
                let (value, expect) = case(flag, s, k, &csv);
                let out = tmp.path().join(format!("{s:?}-{k:?}-{flag}"));
                let mut args = base(flag, &out);
                let what = format!("{s:?} {k:?} --{flag} {value:?}");
                match flag.as_str() {
                    // Given by every run already: checked by the run's task.
                    "task" | "out" => {}
                    "resume" => {
                        // A run stopped after a generation continues.
                        let mut first = args.clone();
                        first.extend(["--stop-after".into(), "1".into()]);
                        run(&first).unwrap_or_else(|e| panic!("{what}: {e}"));
                        args.push("--resume".into());
                    }
                    "config" => args.extend(["--config".into(), conf.display().to_string()]),
                    _ if expect == Expect::Itself => {
                        itself += 1;
                        continue;
                    }
                    _ => {
                        args.push(format!("--{flag}"));
                        args.extend(value.iter().cloned());
                    }
                }
                n += 1;
                match expect {
                    Expect::Refused(says) => {
                        let e = run(&args).expect_err(&format!("{what}: accepted"));
                        assert!(e.contains(says), "{what}: {e}");
                        // The algorithm's and the schedule's refusals say what to do.
                        assert!(
                            !says.contains("means nothing") || e.contains(": drop it, or "),
                            "{what}: the message says what to do: {e}"
                        );
                        assert!(
                            !out.join("manifest.json").exists(),
                            "{what}: refused but a run was written"
                        );
                        refused += 1;
                    }
                    Expect::Config => {
                        let c = resolved(&args).unwrap_or_else(|e| panic!("{what}: {e}"));
                        assert_ne!(c, plain_config, "{what}: accepted and ignored");
                        // A schedule's switch recorded is not enough (it once was recorded and
                        // ignored on body sets): under its schedule, it changes the bodies
                        // trained on. (--graph-neighbours under walk5 is checked by its
                        // configuration only: four bodies hold no body 5 hops away whatever
                        // the graph, so both walks jump alike.)
                        let switch = matches!(
                            (flag.as_str(), k),
                            ("incremental-order", Kind::Incremental)
                                | ("walk-neighbourhood", Kind::Walk5)
                                | ("graph-neighbours", Kind::Walk1)
                        );
                        if switch {
                            let trained = |with: bool| {
                                let dir = tmp.path().join(format!("{s:?}-{k:?}-{flag}-{with}"));
                                let mut a = base("generations", &dir);
                                a.extend(
                                    ["--generations", "12", "--patience", "50"].map(String::from),
                                );
                                if with {
                                    a.push(format!("--{flag}"));
                                    a.extend(value.iter().cloned());
                                }
                                run(&a).unwrap_or_else(|e| panic!("{what}: {e}"));
                                trained_on(&dir)
                            };
                            assert_ne!(trained(true), trained(false), "{what}: recorded, not used");
                        }
                    }
                    Expect::Control => {
                        let exit = run(&args).unwrap_or_else(|e| panic!("{what}: {e}"));
                        let c = config(&out);
                        let rows = std::fs::read_to_string(out.join("generations.csv"))
                            .unwrap()
                            .lines()
                            .count()
                            - 1;
                        match flag.as_str() {
                            "task" | "out" => assert_eq!(c["task"], "cartpole", "{what}"),
                            "space" => assert_eq!(c["bodies"]["space"], "paper", "{what}"),
                            "config" => assert_eq!(c["run"]["popsize"], 11, "{what}"),
                            "stop-after" => {
                                assert_eq!(
                                    (rows, status(&out).as_str()),
                                    (1, "running"),
                                    "{what}: {exit:?}"
                                )
                            }
                            "resume" => {
                                assert_eq!((rows, status(&out).as_str()), (2, "done"), "{what}")
                            }
                            _ => assert_eq!(c, plain_config, "{what}"),
                        }
                    }
                    Expect::Itself => unreachable!(),
                }
            }
        }
    }
    // Every flag on every source, algorithm and schedule: given, or the flag that names the
    // source or the kind itself (and --help).
    assert_eq!(
        n + itself,
        SOURCES.len() * KINDS.len() * flags.len(),
        "{flags:?}"
    );
    assert!(refused >= 150, "{refused}");
}

/// `--threshold` is read by the threshold stop and by the generalist's branch gate: with
/// neither (`--no-threshold-stop` on the baseline, or with `--branch-gate always`) it is
/// refused; a configuration file's threshold or stop is no flag, and is never refused.
#[test]
fn the_threshold_is_refused_where_nothing_reads_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never-written").display().to_string();
    let args = |extra: &[&str]| -> Vec<String> {
        ["--task", "cartpole", "--generations", "2", "--out", &out]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    };
    let e = resolved(&args(&[
        "--algo",
        "baseline",
        "--no-threshold-stop",
        "--threshold",
        "100",
    ]))
    .unwrap_err();
    assert!(
        e.contains("--threshold") && e.contains("nothing reads it"),
        "{e}"
    );
    let e = resolved(&args(&[
        "--no-threshold-stop",
        "--branch-gate",
        "always",
        "--threshold",
        "100",
    ]))
    .unwrap_err();
    assert!(e.contains("--branch-gate always nothing reads it"), "{e}");
    // The generalist's gate reads it without the stop; the baseline's stop reads it.
    let c = resolved(&args(&["--no-threshold-stop", "--threshold", "100"])).unwrap();
    assert_eq!(c["run"]["threshold"], 100.0);
    let c = resolved(&args(&["--algo", "baseline", "--threshold", "100"])).unwrap();
    assert_eq!(c["run"]["threshold"], 100.0);
    // A file's values are not flags: its patience on a baseline run is kept, unread.
    let file = tmp.path().join("c.json");
    std::fs::write(
        &file,
        r#"{"task": "cartpole", "run": {"patience": {"fixed": 5}, "walk_neighbourhood": "up_to"}}"#,
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let c = resolved(&args(&["--config", f, "--algo", "baseline"])).unwrap();
    assert_eq!(c["run"]["patience"]["fixed"], 5, "{c}");
    // The file's algorithm decides what a flag means.
    let e = resolved(&args(&[
        "--config",
        f,
        "--algo",
        "baseline",
        "--split",
        "nonstrict",
    ]))
    .unwrap_err();
    assert!(
        e.contains("--split") && e.contains("--algo baseline"),
        "{e}"
    );
}

/// A study lays the flags after `--` over groups of several algorithms and schedules: a flag
/// is accepted when at least one planned run uses it (recorded in every run, read by those),
/// refused when none does.
#[test]
fn a_study_accepts_a_flag_one_of_its_groups_uses_and_refuses_one_none_uses() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = |name: &str, flags: &[&str]| -> Result<Value, String> {
        let out = tmp.path().join(name);
        let mut a: Vec<String> = [
            "generalist",
            "study",
            "plan",
            "cartpole",
            "--budget",
            "small",
        ]
        .map(String::from)
        .into();
        a.extend(["--runs".into(), "1".into(), "--out".into()]);
        a.push(out.display().to_string());
        a.extend(flags.iter().map(|s| s.to_string()));
        generalist_cli::run(a).map_err(|e| format!("{e:#}"))?;
        let text = std::fs::read_to_string(out.join("study.json")).unwrap();
        Ok(serde_json::from_str(&text).unwrap())
    };
    let runs = |p: &Value| -> Vec<Value> {
        p["runs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["config"]["run"].clone())
            .collect()
    };
    // Every comparison: the schedules comparison's walk5 group reads --walk-neighbourhood,
    // the others carry it unread.
    let p = plan("walks", &["--", "--walk-neighbourhood", "up-to"]).unwrap();
    let all = runs(&p);
    assert!(all.iter().any(|r| r["schedule"] == "walk5"));
    assert!(
        all.iter().all(|r| r["walk_neighbourhood"] == "up_to"),
        "{all:?}"
    );
    // The set-size runs only: none walks.
    let e = plan(
        "sizes",
        &["--only", "sizes", "--", "--walk-neighbourhood", "up-to"],
    )
    .unwrap_err();
    assert!(
        e.contains("--walk-neighbourhood chooses the random walks' moves")
            && e.contains("with --schedule incremental, which does not walk, it means nothing")
            && e.contains("drop it, or use --schedule walk5"),
        "{e}"
    );
    assert!(!tmp.path().join("sizes").join("study.json").exists());
    // Groups of several kinds, none of them walk5: the plan's kinds are named.
    let e = plan(
        "evaluations",
        &[
            "--only",
            "evaluations",
            "--",
            "--walk-neighbourhood",
            "up-to",
        ],
    )
    .unwrap_err();
    assert!(
        e.contains("no run of this plan reads it (it plans generalist · incremental, baseline"),
        "{e}"
    );
    // The baseline-vs-proposed comparison: the generalist group branches, so --patience is
    // used; baseline set-size runs alone never branch.
    plan(
        "patience",
        &["--only", "evaluations", "--", "--patience", "7"],
    )
    .unwrap();
    let e = plan(
        "baseline",
        &[
            "--only",
            "sizes",
            "--algo",
            "baseline",
            "--",
            "--patience",
            "7",
        ],
    )
    .unwrap_err();
    assert!(
        e.contains("--patience") && e.contains("--algo baseline"),
        "{e}"
    );
    // A plan of one learning body only: nothing to split off.
    let e = plan(
        "one",
        &[
            "--only",
            "sizes",
            "--sizes",
            "1",
            "--",
            "--split",
            "nonstrict",
        ],
    )
    .unwrap_err();
    assert!(
        e.contains("--split") && e.contains("one learning body"),
        "{e}"
    );
    // One group of several runs says it as a run would.
    let e = plan(
        "walk1",
        &[
            "--only",
            "sizes",
            "--sizes",
            "16",
            "--schedule",
            "walk1",
            "--",
            "--incremental-order",
            "param1-fastest",
        ],
    )
    .unwrap_err();
    assert!(
        e.contains(
            "with --schedule walk1 it means nothing: drop it, or use --schedule incremental"
        ),
        "{e}"
    );
}

/// On one learning body, whatever names it, every schedule trains on that body and a cluster
/// of one body has no outlier: the schedule flags and the split's are refused, and with
/// `--single-stagnation continue` (that cluster never branches) the patience and the gate.
#[test]
fn one_learning_body_refuses_the_schedule_and_split_flags() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("one.csv");
    std::fs::write(&csv, "pole_mass,pole_half_length\n0.1,0.5\n").unwrap();
    let out = tmp.path().join("never-written").display().to_string();
    let ones: [&[&str]; 4] = [
        &["--set-size", "1"],
        &["--lattice", "0.1:0.1:1,0.5:0.1:1"],
        &["--bodies", csv.to_str().unwrap()],
        &["--sample", "1:3"],
    ];
    for one in ones {
        let args = |extra: &[&str]| -> Vec<String> {
            ["--task", "cartpole", "--generations", "2", "--out", &out]
                .iter()
                .chain(one)
                .chain(extra)
                .map(|s| s.to_string())
                .collect()
        };
        let plain = resolved(&args(&[])).unwrap_or_else(|e| panic!("{one:?}: {e}"));
        assert_eq!(plain["set_size"], 1, "{one:?}");
        for flag in [
            &["--schedule", "walk1"][..],
            &["--walk-neighbourhood", "up-to"],
            &["--split", "nonstrict"],
            &["--refresh-after-split"],
            &["--single-stagnation", "continue", "--patience", "3"],
            &["--single-stagnation", "continue", "--branch-gate", "always"],
        ] {
            let e = resolved(&args(flag)).expect_err(&format!("{one:?} {flag:?}: accepted"));
            assert!(
                e.contains("with one learning body") && e.contains("learn on more bodies"),
                "{one:?} {flag:?}: {e}"
            );
        }
        // What one body reads: its stagnation rule, the patience and the gate of a cluster
        // that branches (and ends: it has no outlier).
        for flag in [
            &["--single-stagnation", "continue"][..],
            &["--patience", "3"],
            &["--branch-gate", "always"],
        ] {
            let c = resolved(&args(flag)).unwrap_or_else(|e| panic!("{one:?} {flag:?}: {e}"));
            assert_ne!(c, plain, "{one:?} {flag:?}");
        }
    }
    // The baseline's reason comes first: it has no schedule on any number of bodies.
    let e = resolved(
        &[
            "--task",
            "cartpole",
            "--out",
            &out,
            "--set-size",
            "1",
            "--algo",
            "baseline",
        ]
        .iter()
        .chain(&["--schedule", "walk1"])
        .map(|s| s.to_string())
        .collect::<Vec<_>>(),
    )
    .unwrap_err();
    assert!(e.contains("with --algo baseline it means nothing"), "{e}");
}
