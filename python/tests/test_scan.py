"""casimir.load_scan: a scan made by `casimir scan`, read as its merged table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import Cli

import casimir

#: Three separations of two intruders (D = 4 d) in a 24 d box, 10 windows of
#: 2 t0 each.
SCAN = """version = 1
preset = "paper-l60"
[set]
"box.size" = 24.0
"intruders.diameter" = 4.0
"run.equilibration" = 2.0
"run.window" = 2.0
"run.duration" = 20.0
[vary]
"intruders.separation" = [6.0, 9.0, 12.0]
"""


@pytest.fixture(scope="module")
def scan(cli: Cli, tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("scan")
    (tmp / "scan.toml").write_text(SCAN)
    cli("scan", tmp / "scan.toml", "--out", tmp / "out", "--quiet")
    return tmp / "out"


def test_load_scan_as_arrays(cli: Cli, scan: Path) -> None:
    t = casimir.load_scan(scan, as_pandas=False)
    assert isinstance(t, dict)
    assert list(t)[:4] == ["index", "point", "intruders.separation", "status"]
    assert t["index"].dtype == np.int64 and list(t["index"]) == [0, 1, 2]
    assert list(t["status"]) == ["done"] * 3
    np.testing.assert_array_equal(t["intruders.separation"], [6.0, 9.0, 12.0])
    np.testing.assert_array_equal(t["separation_d"], [6.0, 9.0, 12.0])
    for k in ("f_d_over_t0", "f_d_over_t0_stderr", "theory_f_d_over_t0_full", "temperature_e0"):
        assert t[k].dtype == np.float64 and t[k].shape == (3,) and np.all(np.isfinite(t[k])), k
    assert t["f_stderr_reliable"].dtype == np.bool_
    # Nothing was written into the scan's folder; the merged table of
    # `casimir merge` reads back to the same values.
    assert not (scan / "merged.csv").exists()
    cli("merge", scan, "--out", scan.parent / "merged" / "merged.csv", "--quiet")
    m = casimir.load_scan(scan.parent / "merged" / "merged.csv", as_pandas=False)
    assert m.keys() == t.keys()
    for k in t:
        np.testing.assert_array_equal(m[k], t[k])
    # Each point's force is its run's.
    point = casimir.load(next((scan / "points").iterdir()))
    mean = point.summary["force"]["mean_reduced"]
    assert np.min(np.abs(t["f_d_over_t0"] - mean)) <= 1e-12 * abs(mean)


def test_load_scan_as_pandas(scan: Path) -> None:
    pd = pytest.importorskip("pandas")
    df = casimir.load_scan(scan)
    assert isinstance(df, pd.DataFrame) and len(df) == 3
    np.testing.assert_array_equal(df["separation_d"].to_numpy(), [6.0, 9.0, 12.0])


def test_load_scan_of_something_else(tmp_path: Path) -> None:
    with pytest.raises(casimir.SceneError, match="not a scan folder"):
        casimir.load_scan(tmp_path)
    with pytest.raises(casimir.SceneError, match="does not exist"):
        casimir.load_scan(tmp_path / "none")
