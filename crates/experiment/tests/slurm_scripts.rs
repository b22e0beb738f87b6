//! Golden files of the Slurm scripts `generalist study slurm` writes. The run-specific parts
//! (the temporary study directory) are replaced by `@TMP@`. After a deliberate change, write
//! the expected files again with `UPDATE_GOLDEN=1 cargo test -p experiment --test
//! slurm_scripts` and read the diff.
use std::path::{Path, PathBuf};
use std::process::Command;

use experiment::slurm::{self, SlurmOptions};
use experiment::study::{self, PlanSpec};
use experiment::Overrides;

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/slurm")
}

/// A CartPole plan of sizes 1 and 4 with `runs` runs per configuration (8 × runs runs: the
/// set sizes, then the equal-evaluations and schedule comparisons at 64).
fn plan(dir: &Path, runs: usize) -> usize {
    let spec = PlanSpec {
        runs: Some(runs),
        generations: Some(30),
        sizes: Some(vec![1, 4]),
        overrides: Overrides {
            task: Some(registry::CARTPOLE),
            ..Default::default()
        },
        first_seed: 1,
        ..Default::default()
    };
    study::write_plan(dir, &spec).unwrap().runs.len()
}

/// Compare `path` (with `tmp` replaced by `@TMP@`) with the golden file `name`, and check that
/// bash can parse it.
fn golden(path: &Path, tmp: &Path, name: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    let tmp = std::fs::canonicalize(tmp).unwrap();
    let text = text.replace(tmp.to_str().unwrap(), "@TMP@");
    let expected = golden_dir().join(name);
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::create_dir_all(golden_dir()).unwrap();
        std::fs::write(&expected, &text).unwrap();
    }
    let want = std::fs::read_to_string(&expected)
        .unwrap_or_else(|e| panic!("{}: {e} (UPDATE_GOLDEN=1 writes it)", expected.display()));
    assert!(
        text == want,
        "{} differs from {}:\n{text}",
        path.display(),
        expected.display()
    );
    let parsed = Command::new("bash").arg("-n").arg(path).status().unwrap();
    assert!(parsed.success(), "bash -n {}", path.display());
}

#[test]
fn a_chunked_array_with_every_option() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    assert_eq!(plan(&dir, 2), 16);
    let mut opts = SlurmOptions::new(tmp.path().join("bin").join("generalist"));
    opts.partition = Some("short,long".into());
    opts.time = Some("1-12:00:00".into());
    opts.cpus_per_task = 2;
    opts.max_parallel = Some(4);
    opts.account = Some("evo-lab".into());
    opts.mem = Some("2G".into());
    opts.runs_per_task = 3;
    let s = slurm::write_scripts(&dir, &opts).unwrap();
    assert_eq!((s.runs, s.tasks, s.arrays.len()), (16, 6, 1));
    assert!(dir.join("slurm/logs").is_dir());
    golden(&s.arrays[0].path, tmp.path(), "chunked-array.sbatch");
    golden(&s.report, tmp.path(), "chunked-report.sbatch");
}

#[test]
fn a_plan_over_max_array_size_is_split() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    assert_eq!(plan(&dir, 130), 1040);
    let s = slurm::write_scripts(&dir, &SlurmOptions::new("generalist")).unwrap();
    assert_eq!((s.runs, s.tasks), (1040, 1040));
    let arrays: Vec<(usize, usize)> = s.arrays.iter().map(|a| (a.offset, a.tasks)).collect();
    assert_eq!(arrays, [(0, 1000), (1000, 40)]);
    golden(&s.arrays[0].path, tmp.path(), "split-array-0.sbatch");
    golden(&s.arrays[1].path, tmp.path(), "split-array-1.sbatch");
    golden(&s.report, tmp.path(), "split-report.sbatch");
    assert!(s.commands().contains("--dependency=afterany:$a0:$a1"));

    // Written again with two runs a task, one array is enough: the split ones go.
    let mut opts = SlurmOptions::new("generalist");
    opts.runs_per_task = 2;
    let again = slurm::write_scripts(&dir, &opts).unwrap();
    assert_eq!(again.tasks, 520);
    let mut names: Vec<String> = std::fs::read_dir(dir.join("slurm"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["array.sbatch", "logs", "report.sbatch"]);
}

#[test]
fn no_plan_and_unsafe_paths_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let e = slurm::write_scripts(tmp.path(), &SlurmOptions::new("generalist")).unwrap_err();
    assert!(e.to_string().contains("generalist study plan"), "{e}");
    let dir = tmp.path().join("my study");
    plan(&dir, 1);
    let e = slurm::write_scripts(&dir, &SlurmOptions::new("generalist")).unwrap_err();
    assert!(e.to_string().contains("plain path"), "{e}");
    assert!(e.to_string().contains("`mv`"), "{e}");
}

#[test]
fn the_printed_submit_lines_are_shell_quoted() {
    // A `;` is a legal path character that #SBATCH lines carry; pasted unquoted, the printed
    // line would run `id` (issue 19, row 11). Each line, run by a shell with `sbatch` a
    // function that prints its last argument, must name the script and run nothing else.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sl").join("semi;id");
    plan(&dir, 2);
    let s = slurm::write_scripts(&dir, &SlurmOptions::new("generalist")).unwrap();
    let text = s.commands();
    let script = format!(
        "sbatch() {{ for a; do last=$a; done; printf '%s\\n' \"$last\"; }}\n{text}\necho \"$a0\"\n"
    );
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(&script)
        .output()
        .unwrap();
    let got = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{got}");
    assert!(
        !got.contains("uid="),
        "a pasted line ran `id`:\n{text}\n{got}"
    );
    assert!(got.contains("semi;id/slurm/report.sbatch"), "{text}\n{got}");
    assert!(got.contains("semi;id/slurm/array.sbatch"), "{text}\n{got}");
}
