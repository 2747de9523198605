"""intman.compare: a comparison in-process, with worker processes, as tables."""

import numpy as np

import intman
from conftest import intman_cli, read_csv_columns

# streams.csv's columns that are timings (and differ from run to run).
TIMING_COLUMNS = {"wall_s"}


def _short_scenario(tmp_path):
    sc = intman.Scenario.load("sim-2")
    sc.update(duration_s=40.0, warmup_s=5.0)
    path = tmp_path / "short.toml"
    path.write_text(sc.to_toml())
    return str(path)


def test_compare_gives_the_tables_of_intman_compare(tmp_path, intman_exe):
    scenario = _short_scenario(tmp_path)
    r = intman.compare(scenario, ["ttr", "fcfs"], rates=[0.1], streams=2, jobs=2,
                       out=tmp_path / "py")
    assert r.report["jobs"] == 4 and r.report["failed"] == 0 and not r.report["interrupted"]
    assert list(r.tables["policy"]) == ["ttr", "fcfs"] or set(r.tables["policy"]) == {"ttr", "fcfs"}
    assert len(r.streams) == 4
    intman_cli("compare", "--quiet", "--scenario", scenario, "--policies", "ttr,fcfs", "--rates",
               "0.1", "--streams", "2", "-j", "2", "--backend", "kinematic",
               "--out", str(tmp_path / "cli"))
    for name, array in (("tables.csv", r.tables), ("streams.csv", r.streams)):
        cli = read_csv_columns(tmp_path / "cli" / name)
        assert list(array.dtype.names) == list(cli)
        for col, texts in cli.items():
            if col in TIMING_COLUMNS:
                continue
            got = array[col]
            if got.dtype.kind == "f":
                expected = np.array([float(t) if t else np.nan for t in texts])
                assert np.array_equal(got, expected, equal_nan=True), (name, col)
            else:
                assert [str(v) for v in got.tolist()] == texts, (name, col)
    assert set(r.to_pandas()) == {"tables", "streams"}


def test_compare_without_out_leaves_no_directory(tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    tempfile.tempdir = None
    try:
        r = intman.compare(_short_scenario(tmp_path), "ttr", rates=[0.1], streams=1, jobs=1)
    finally:
        tempfile.tempdir = None
    assert r.out is None and len(r.streams) == 1
    assert list((tmp_path / "tmp").iterdir()) == []
