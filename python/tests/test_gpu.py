"""A run on the GPU engine where an adapter exists (lavapipe will do), and a
clear error where none does. CASIMIR_REQUIRE_GPU=1 makes the adapter
mandatory, as for the Rust tests."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import small

import casimir

#: The small box on the GPU engine: two windows of 1 t0 without equilibration.
GPU = {"run__engine": "gpu", "run__equilibration": 0, "run__window": 1, "run__duration": 2}


def _adapter() -> str:
    adapter = casimir.gpu_adapter()
    if adapter is None:
        if os.environ.get("CASIMIR_REQUIRE_GPU") == "1":
            pytest.fail("CASIMIR_REQUIRE_GPU=1 but no GPU adapter is usable")
        pytest.skip("no GPU adapter (set CASIMIR_REQUIRE_GPU=1 to require one)")
    return adapter


def test_gpu_run_where_an_adapter_exists() -> None:
    _adapter()
    run = casimir.run(small(**GPU), progress=False)
    s = run.summary
    assert s["engine"] == "gpu" and s["complete"] is True
    assert s["force"]["windows"] == 2
    assert run.force["f12_x_e0_per_d"].shape == (2,)
    assert np.all(np.isfinite(run.force["f12_x_e0_per_d"]))
    assert s["temperature"] > 0


def test_gpu_run_without_an_adapter_raises_a_clear_error(tmp_path) -> None:
    # No Vulkan driver to be found, and no other backend asked for.
    env = dict(
        os.environ,
        VK_ICD_FILENAMES=str(tmp_path / "none.json"),
        VK_DRIVER_FILES=str(tmp_path / "none.json"),
        WGPU_BACKEND="vulkan",
    )
    code = (
        "import casimir, sys\n"
        "sys.path.insert(0, sys.argv[1])\n"
        "from conftest import small\n"
        "scene = small(run__engine='gpu', run__equilibration=0, run__window=1, run__duration=2)\n"
        "assert casimir.gpu_adapter() is None\n"
        "try:\n"
        "    casimir.run(scene, out=sys.argv[2], progress=False)\n"
        "except casimir.RunError as e:\n"
        "    print('RunError:', e)\n"
    )
    out = tmp_path / "out"
    r = subprocess.run(
        [sys.executable, "-c", code, os.path.dirname(__file__), str(out)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("RunError: no GPU adapter"), r.stdout + r.stderr
    assert not (out / "summary.json").exists()
