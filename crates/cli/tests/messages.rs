//! What a user reads when a command line is wrong: one `error:` prefix, each thing said once,
//! in plain words, and exit status 2 for a command line that does not parse (1 for a command
//! that ran and failed).
use std::process::Command;

/// `generalist ARGS`: exit status and stderr.
fn run(args: &[&str]) -> (Option<i32>, String) {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_generalist"))
        .args(args)
        .current_dir(tmp.path())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// One `error: ` at the start, nowhere else, and no word said twice in a row.
fn said_once(args: &[&str], err: &str) {
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert_eq!(err.matches("error:").count(), 1, "{args:?}: {err}");
    // clap's `--flag <FLAG>` names the flag twice by design: the placeholder is left out.
    let words: Vec<String> = err
        .split_whitespace()
        .filter(|w| !w.starts_with('<'))
        .map(|w| {
            w.trim_matches(|c: char| !c.is_alphanumeric())
                .to_lowercase()
        })
        .filter(|w| !w.is_empty())
        .collect();
    for w in words.windows(2) {
        assert!(w[0] != w[1], "{args:?}: `{}` twice in a row: {err}", w[0]);
    }
}

#[test]
fn a_command_line_that_does_not_parse_is_said_once_and_exits_2() {
    for args in [
        &["rollout", "--morph", "0.1", "--zero"][..],
        &["rollout", "--task", "cartpole", "--morph", "0.1", "--zero"],
        &["evolve", "--out", "x", "--no-such-flag"],
        &["evolve", "--task", "swimmer", "--out", "x"],
        &["study", "run", "somewhere"],
        &["grid", "--task", "ant", "--set", "everything"],
    ] {
        let (code, err) = run(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        said_once(args, &err);
        // The value is shown once, by clap; the reason does not repeat it.
        if args.contains(&"0.1") {
            assert_eq!(
                err.matches("0.1").count(),
                1 + err.matches("e.g. 0.1").count(),
                "{err}"
            );
        }
    }
}

#[test]
fn a_command_that_fails_says_what_to_do_once_and_exits_1() {
    let (code, err) = run(&["evolve", "--out", "x"]);
    assert_eq!(code, Some(1), "{err}");
    said_once(&["evolve"], &err);
    assert!(
        err.starts_with("error: the command line names no task: give --task cartpole|"),
        "{err}"
    );
    let (code, err) = run(&["evaluate", "no-such-run"]);
    assert_eq!(code, Some(1), "{err}");
    said_once(&["evaluate"], &err);
}
