//! The BENCHMARKS tables from criterion result files laid out as criterion writes them.
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use testbed::bench::{estimate, fmt_ns, forward_table, step_table, xnes_table};

/// A criterion result of mean `ns` in `dir` (`dir/new/estimates.json`, as criterion 0.5
/// writes it, with the fields this crate does not read).
fn result(dir: &Path, ns: f64) {
    fs::create_dir_all(dir.join("new")).unwrap();
    let json = format!(
        r#"{{"mean":{{"confidence_interval":{{"confidence_level":0.95,"lower_bound":1.0,"upper_bound":2.0}},"point_estimate":{ns},"standard_error":0.1}},"median":{{"point_estimate":1.0}}}}"#
    );
    fs::write(dir.join("new").join("estimates.json"), json).unwrap();
}

#[test]
fn durations_keep_three_or_four_digits() {
    assert_eq!(fmt_ns(12.34), "12.3 ns");
    assert_eq!(fmt_ns(999.9), "999.9 ns");
    assert_eq!(fmt_ns(1_000.0), "1.00 µs");
    assert_eq!(fmt_ns(4_567.0), "4.57 µs");
    assert_eq!(fmt_ns(7_890_123.0), "7.890 ms");
}

#[test]
fn an_estimate_is_the_mean_and_a_missing_or_broken_file_is_none() {
    let dir = tempfile::tempdir().unwrap();
    result(&dir.path().join("a"), 321.5);
    assert_eq!(estimate(&dir.path().join("a")), Some(321.5));
    assert_eq!(estimate(&dir.path().join("none")), None);
    fs::create_dir_all(dir.path().join("b/new")).unwrap();
    fs::write(dir.path().join("b/new/estimates.json"), "{}").unwrap();
    assert_eq!(estimate(&dir.path().join("b")), None);
}

#[test]
fn the_step_table_sets_each_env_beside_its_raw_loop_and_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    result(&dir.path().join("step_cartpole/env"), 200.0);
    result(&dir.path().join("step_cartpole/raw"), 100.0);
    result(&dir.path().join("step_cartpole/lockstep"), 140.0);
    result(&dir.path().join("step_ant/env"), 50_000.0);
    result(&dir.path().join("step_ant/raw"), 40_000.0);
    result(&dir.path().join("step_biped/env"), 1.0); // no raw loop: missing
    let python = BTreeMap::from([("ant".to_string(), 150.0), ("biped".to_string(), 9.0)]);
    let table = step_table(dir.path(), &["cartpole", "ant", "biped"], &python);
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 5, "{table}");
    assert!(rows[0]
        .starts_with("| task | our env step | raw simulator loop | ours ÷ raw | lockstep step |"));
    assert_eq!(
        rows[2],
        "| cartpole | 200.0 ns | 100.0 ns | 2.000× | 140.0 ns | 1.400× | — | — |"
    );
    assert_eq!(
        rows[3],
        "| ant | 50.00 µs | 40.00 µs | 1.250× | — | — | 150.00 µs | 3.0× |"
    );
    assert_eq!(
        rows[4],
        "| biped | (missing) | (missing) | | — | | 9.00 µs | |"
    );
}

#[test]
fn the_forward_table_compares_one_state_with_a_batch_where_measured() {
    let dir = tempfile::tempdir().unwrap();
    result(&dir.path().join("forward_cartpole/one"), 80.0);
    result(&dir.path().join("forward_cartpole/batch"), 20.0);
    result(&dir.path().join("forward_cartpole/batch-sign"), 10.0);
    result(&dir.path().join("forward_ant/one"), 1_000.0);
    let table = forward_table(dir.path(), &["cartpole", "ant", "biped"]);
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(rows.len(), 4, "{table}");
    assert_eq!(
        rows[2],
        "| cartpole | 80.0 ns | 20.0 ns | 4.00× | 10.0 ns | 8.00× |"
    );
    assert_eq!(rows[3], "| ant | 1.00 µs | — | — | — | — |");
}

#[test]
fn the_xnes_table_lists_each_dimension_once_in_order_where_measured() {
    let dir = tempfile::tempdir().unwrap();
    result(&dir.path().join("xnes_generation/lambda12/246"), 2_500.0);
    result(&dir.path().join("xnes_generation/lambda8/121"), 800.0);
    let table = xnes_table(dir.path(), [246, 121, 999, 246]);
    let rows: Vec<&str> = table.lines().collect();
    assert_eq!(
        rows,
        [
            "| xNES generation (ask + tell) | time |",
            "|---|---:|",
            "| d = 121 | 800.0 ns |",
            "| d = 246 | 2.50 µs |",
        ]
    );
}
