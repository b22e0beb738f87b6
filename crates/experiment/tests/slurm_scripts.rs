//! Golden files of the Slurm scripts `generalist study slurm` writes. The run-specific parts
//! (the temporary study directory) are replaced by `@TMP@`. After a deliberate change, write
//! the expected files again with `UPDATE_GOLDEN=1 cargo test -p experiment --test
//! slurm_scripts` (which then fails, saying what it wrote), read the diff, and run the tests
//! again without it: a passing run has compared every script with the committed files.
use std::path::{Path, PathBuf};
use std::process::Command;

use experiment::slurm::{self, SlurmOptions};
use experiment::study::{self, Comparison, PlanSpec, Select, StudyRunOptions};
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

/// The golden files a test compares its scripts with. With `UPDATE_GOLDEN` set it writes
/// them instead, and fails when dropped, naming them: an update never passes for a
/// comparison.
struct Golden {
    update: bool,
    written: Vec<String>,
}

impl Golden {
    fn new() -> Self {
        Golden {
            update: std::env::var_os("UPDATE_GOLDEN").is_some(),
            written: Vec::new(),
        }
    }

    /// Compare `path` (with `tmp` replaced by `@TMP@`) with the golden file `name` (or
    /// write it), and check that bash can parse it.
    fn check(&mut self, path: &Path, tmp: &Path, name: &str) {
        let parsed = Command::new("bash").arg("-n").arg(path).status().unwrap();
        assert!(parsed.success(), "bash -n {}", path.display());
        let text = std::fs::read_to_string(path).unwrap();
        let tmp = std::fs::canonicalize(tmp).unwrap();
        let text = text.replace(tmp.to_str().unwrap(), "@TMP@");
        let expected = golden_dir().join(name);
        if self.update {
            let old = std::fs::read_to_string(&expected).ok();
            std::fs::create_dir_all(golden_dir()).unwrap();
            std::fs::write(&expected, &text).unwrap();
            let how = match old {
                Some(old) if old == text => "unchanged",
                Some(_) => "changed",
                None => "new",
            };
            self.written.push(format!("{} ({how})", expected.display()));
            return;
        }
        let want = std::fs::read_to_string(&expected)
            .unwrap_or_else(|e| panic!("{}: {e} (UPDATE_GOLDEN=1 writes it)", expected.display()));
        assert!(
            text == want,
            "{} differs from {}:\n{text}",
            path.display(),
            expected.display()
        );
    }
}

impl Drop for Golden {
    fn drop(&mut self) {
        if self.update && !std::thread::panicking() {
            panic!(
                "UPDATE_GOLDEN is set: wrote {} golden file(s) instead of comparing:\n  {}\n\
                 read the diff, then run the tests again without UPDATE_GOLDEN",
                self.written.len(),
                self.written.join("\n  ")
            );
        }
    }
}

#[test]
fn a_chunked_array_with_every_option() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    assert_eq!(plan(&dir, 2), 16);
    let setup = tmp.path().join("setup.sh");
    std::fs::write(
        &setup,
        "module load gcc/12 # a comment\nsource \"$HOME/venv/bin/activate\"",
    )
    .unwrap();
    let mut opts = SlurmOptions::new(tmp.path().join("bin").join("generalist"));
    opts.partition = Some("short,long".into());
    opts.time = Some("1-12:00:00".into());
    opts.cpus_per_task = 2;
    opts.max_parallel = Some(4);
    opts.account = Some("evo-lab".into());
    opts.mem = Some("2G".into());
    opts.runs_per_task = 3;
    opts.sbatch_args = vec![
        "--qos=long".into(),
        "--constraint=avx2".into(),
        "--mail-type=END".into(),
    ];
    opts.report_sbatch_args = vec!["--qos=short".into()];
    opts.setup = Some(setup);
    opts.report_time = "45".into();
    opts.report_mem = "3G".into();
    let s = slurm::write_scripts(&dir, &opts).unwrap();
    assert_eq!((s.runs, s.done, s.tasks, s.arrays.len()), (16, 0, 6, 1));
    // Shards count from 1: array tasks 1 to 6 run `--shard K/6`.
    assert_eq!(s.arrays[0].indices, "1-6");
    assert!(dir.join("slurm/logs").is_dir());
    let mut g = Golden::new();
    g.check(&s.arrays[0].path, tmp.path(), "chunked-array.sbatch");
    g.check(&s.report, tmp.path(), "chunked-report.sbatch");
}

/// A CartPole plan of the set sizes 1 and 4 only, 3 runs each (runs 0-2 of size 1, 3-5 of
/// size 4), short and scored on no set, so that its runs can be done for real.
fn small_plan(dir: &Path) {
    let spec = PlanSpec {
        runs: Some(3),
        generations: Some(3),
        sizes: Some(vec![1, 4]),
        only: Some(vec![Comparison::Sizes]),
        evaluate: Some(vec![]),
        overrides: Overrides {
            task: Some(registry::CARTPOLE),
            ..Default::default()
        },
        first_seed: 1,
        ..Default::default()
    };
    assert_eq!(study::write_plan(dir, &spec).unwrap().runs.len(), 6);
}

fn run(dir: &Path, select: Select) {
    let opts = StudyRunOptions {
        threads: Some(1),
        parallel: Some(1),
        ..Default::default()
    };
    let results = study::run_study(dir, select, &opts, &|_| {}).unwrap();
    for (k, r) in results {
        assert!(
            matches!(r, study::RunResult::Completed | study::RunResult::Skipped),
            "run {k}: {r:?}"
        );
    }
}

#[test]
fn the_arrays_hold_the_unfinished_runs_only() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("study");
    small_plan(&dir);
    let fresh = slurm::write_scripts(&dir, &SlurmOptions::new("generalist")).unwrap();
    assert_eq!((fresh.done, fresh.tasks), (0, 6));
    assert_eq!(fresh.arrays[0].indices, "0-5");

    run(&dir, Select::Index(0));
    run(&dir, Select::Index(3));
    let mut g = Golden::new();
    // One run a task: the array indices are the runs not done.
    let s = slurm::write_scripts(&dir, &SlurmOptions::new("generalist")).unwrap();
    assert_eq!((s.runs, s.done, s.plan_tasks, s.tasks), (6, 2, 6, 4));
    assert_eq!(s.arrays[0].indices, "1-2,4-5");
    g.check(&s.arrays[0].path, tmp.path(), "unfinished-array.sbatch");
    // Two runs a task: shard 1/3 (runs 0 and 3) is done, shards 2/3 and 3/3 are not.
    let mut opts = SlurmOptions::new("generalist");
    opts.runs_per_task = 2;
    let s = slurm::write_scripts(&dir, &opts).unwrap();
    assert_eq!((s.done, s.plan_tasks, s.tasks), (2, 3, 2));
    assert_eq!(s.arrays[0].indices, "2-3");
    g.check(
        &s.arrays[0].path,
        tmp.path(),
        "unfinished-shards-array.sbatch",
    );

    // Everything done: no array, the report alone, submitted without a dependency.
    run(&dir, Select::All);
    let s = slurm::write_scripts(&dir, &SlurmOptions::new("generalist")).unwrap();
    assert_eq!((s.done, s.tasks, s.arrays.len()), (6, 0, 0));
    assert!(!dir.join("slurm/array.sbatch").exists());
    assert!(s.report.is_file());
    assert_eq!(
        s.commands(),
        format!("  sbatch '{}'", s.report.display()),
        "{}",
        s.commands()
    );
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
    let mut g = Golden::new();
    g.check(&s.arrays[0].path, tmp.path(), "split-array-0.sbatch");
    g.check(&s.arrays[1].path, tmp.path(), "split-array-1.sbatch");
    g.check(&s.report, tmp.path(), "split-report.sbatch");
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
