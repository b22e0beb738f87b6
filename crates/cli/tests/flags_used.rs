//! No `evolve` flag is accepted and ignored: every flag of `generalist evolve` (read from the
//! command tree, so a new flag fails this test until it says what it means) is run against
//! every body source — the paper's grid (`--set-size`), a CSV file (`--bodies`), a lattice
//! (`--lattice`) and a sample (`--sample`) — and is either used (the run's configuration, or
//! what the run did, is not what it is without the flag) or refused with a message that says
//! why.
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

/// The value given to `flag` (none for a switch), and what it must do on `s`.
fn case(flag: &str, s: Source, csv: &Path) -> (Vec<String>, Expect) {
    use Expect::{Config, Control, Itself, Refused};
    use Source::{Csv, Grid, Lattice, Sample};
    let body = s != Grid;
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
        "schedule" => ("walk1", Config),
        "algo" => ("baseline", Config),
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
        "patience" => ("5", Config),
        "single-stagnation" => ("continue", Config),
        "split" => ("nonstrict", Config),
        "refresh-after-split" => ("", Config),
        "replace" => ("better-or-equal", Config),
        "branch-gate" => ("always", Config),
        "popsize" => ("9", Config),
        "stdev-init" => ("0.2", Config),
        "incremental-order" => (
            "param1-fastest",
            match s {
                Grid | Lattice => Config,
                Csv | Sample => Refused("have no axes"),
            },
        ),
        "walk-neighbourhood" => ("up-to", Config),
        "graph-neighbours" => (
            "1",
            match s {
                Grid => Refused("walks on the grid"),
                Lattice => Refused("walks along its own axes"),
                Csv | Sample => Config,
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
            "`generalist evolve --{other}` is new: say here what it means on each body source \
             (used, or refused and why)"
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
fn every_evolve_flag_is_used_or_refused_on_every_body_source() {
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
    let mut n = 0;
    let mut refused = 0;
    for s in SOURCES {
        let base = |flag: &str, out: &Path| -> Vec<String> {
            let mut a: Vec<String> = vec!["--task".into(), "cartpole".into()];
            if flag != "generations" {
                a.extend(["--generations".into(), "2".into()]);
            }
            a.extend(source_args(s, &csv));
            a.extend(["--out".into(), out.display().to_string()]);
            a
        };
        let plain = tmp.path().join(format!("{s:?}-plain"));
        run(&base("", &plain)).unwrap_or_else(|e| panic!("{s:?}: {e}"));
        let plain_config = config(&plain);
        // Every run's manifest names its nearest-body rule: physical on the grid, span on a
        // body set.
        let m: Value =
            serde_json::from_str(&std::fs::read_to_string(plain.join("manifest.json")).unwrap())
                .unwrap();
        let rule = if s == Source::Grid {
            "physical"
        } else {
            "span"
        };
        assert_eq!(m["nearest"], rule, "{s:?}");
        for flag in &flags {
            let (value, expect) = case(flag, s, &csv);
            let out = tmp.path().join(format!("{s:?}-{flag}"));
            let mut args = base(flag, &out);
            let what = format!("{s:?} --{flag} {value:?}");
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
                _ if expect == Expect::Itself => continue,
                _ => {
                    args.push(format!("--{flag}"));
                    args.extend(value.iter().cloned());
                }
            }
            n += 1;
            let got = run(&args);
            match expect {
                Expect::Refused(says) => {
                    let e = got.expect_err(&format!("{what}: accepted"));
                    assert!(e.contains(says), "{what}: {e}");
                    assert!(
                        !out.join("manifest.json").exists(),
                        "{what}: refused but a run was written"
                    );
                    refused += 1;
                }
                Expect::Config => {
                    got.unwrap_or_else(|e| panic!("{what}: {e}"));
                    assert_ne!(config(&out), plain_config, "{what}: accepted and ignored");
                    // A schedule's switch recorded is not enough (it once was recorded and
                    // ignored on body sets): under its schedule, it changes the bodies trained on.
                    let schedule = match flag.as_str() {
                        "incremental-order" => Some("incremental"),
                        "walk-neighbourhood" => Some("walk5"),
                        "graph-neighbours" => Some("walk1"),
                        _ => None,
                    };
                    if let Some(schedule) = schedule {
                        let trained = |with: bool| {
                            let dir = tmp.path().join(format!("{s:?}-{flag}-{with}"));
                            let mut a = base("generations", &dir);
                            a.extend(
                                [
                                    "--generations",
                                    "12",
                                    "--patience",
                                    "50",
                                    "--schedule",
                                    schedule,
                                ]
                                .map(String::from),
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
                    let exit = got.unwrap_or_else(|e| panic!("{what}: {e}"));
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
    // Every flag on every source but the source's own flag and --help.
    assert_eq!(n, SOURCES.len() * (flags.len() - 2), "{flags:?}");
    assert!(refused >= 20, "{refused}");
}
