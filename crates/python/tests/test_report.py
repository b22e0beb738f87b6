"""The report's tidy tables (`generalist report`) each load with one `pandas.read_csv`, as
`crates/report/src/tidy.rs` promises: pandas is one of the suite's requirements, so this runs
wherever the suite does (the Rust test `tidy_tables_load_with_one_read_csv` checks the same
dialect without Python)."""
import shutil
import subprocess

import pandas as pd


def test_every_table_of_a_report_loads_with_one_read_csv(cartpole_run, generalist_bin, tmp_path):
    runs = tmp_path / "runs"
    shutil.copytree(cartpole_run, runs / "cartpole")
    out = tmp_path / "report"
    subprocess.run(
        [str(generalist_bin), "report", str(runs), "--out", str(out), "--no-gallery"],
        check=True, capture_output=True, text=True,
    )
    tables = sorted(out.glob("*.csv"))
    names = {p.name for p in tables}
    assert {"runs.csv", "scores.csv"} <= names, names
    for p in tables:
        df = pd.read_csv(p)
        assert len(df) > 0, f"{p.name}: no rows"
        assert len(df.columns) == len(set(df.columns)), p.name
        assert not any(str(c).startswith("Unnamed") for c in df.columns), f"{p.name}: {list(df.columns)}"
        for cell in ("i", "j"):
            if cell in df:
                assert str(df[cell].dtype).startswith("int"), f"{p.name}: {cell} is {df[cell].dtype}"
    runs_table = pd.read_csv(out / "runs.csv")
    assert list(runs_table["run"]) == ["cartpole"]
    scores = pd.read_csv(out / "scores.csv")
    assert set(scores["set"]) == {"default", "local"}
    # Numbers are numbers (the rewards, and the bodies' parameters), not text.
    for col in ("first", "nearest", "best", "pole_mass_kg", "pole_half_length_m"):
        assert pd.api.types.is_numeric_dtype(scores[col]), f"{col} is {scores[col].dtype}"
    # The 2 x 2 learning set's local band: 8 x 8 cells less the learning ones.
    assert (scores["set"] == "local").sum() == 8 * 8 - 4
