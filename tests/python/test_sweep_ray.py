"""`rotorsim.sweep` on the local backend and on a local Ray instance: the same
samples.csv, and a resumed Ray campaign that skips the finished pairs."""

import shutil
import subprocess
import time
from pathlib import Path

import pytest

import rotorsim

ray = pytest.importorskip("ray")

ROOT = Path(__file__).resolve().parents[2]
CAMPAIGN = str(Path(__file__).parent / "data" / "short-campaign.toml")


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def test_local_backend_equals_the_cli(tmp_path):
    s = rotorsim.sweep(CAMPAIGN, out=tmp_path / "py")
    r = subprocess.run(
        [str(ROOT / "target/release/rotorsim"), "sweep", "--campaign", CAMPAIGN, "--out", str(tmp_path / "cli"), "--quiet"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "py/samples.csv").read_text() == (tmp_path / "cli/samples.csv").read_text()
    assert s["campaign"] == "short"


def test_ray_backend_gives_the_local_samples_csv(tmp_path, local_ray):
    local = rotorsim.sweep(CAMPAIGN, out=tmp_path / "local")
    t = time.monotonic()
    remote = rotorsim.sweep(CAMPAIGN, backend="ray", out=tmp_path / "ray", chunk_size=3)
    assert time.monotonic() - t < 120
    a = (tmp_path / "local/samples.csv").read_text()
    b = (tmp_path / "ray/samples.csv").read_text()
    assert a == b
    assert a.count("\n") == 1 + 12 * 2
    for k in ["campaign", "controllers"]:
        assert local[k] == remote[k]
    assert (tmp_path / "ray/summary.json").read_text() == (tmp_path / "local/summary.json").read_text()


def test_ray_resume_skips_finished_pairs(tmp_path, local_ray):
    full = tmp_path / "full"
    rotorsim.sweep(CAMPAIGN, out=full)
    # an interrupted campaign: the header and the first 10 finished pairs
    part = tmp_path / "part"
    part.mkdir()
    shutil.copy(full / "campaign.id", part / "campaign.id")
    lines = (full / "samples.csv").read_text().splitlines(keepends=True)
    (part / "samples.csv").write_text("".join(lines[:11]))
    _, _, _, pending = rotorsim._native.sweep_plan(CAMPAIGN, str(part), None, True)
    assert len(pending) == 24 - 10
    rotorsim.sweep(CAMPAIGN, backend="ray", out=part, resume=True)
    assert (part / "samples.csv").read_text() == (full / "samples.csv").read_text()
    # without resume, an existing campaign folder is refused (naming the keyword,
    # as the local backend does), and nothing is lost
    with pytest.raises(ValueError, match=r"resume=True"):
        rotorsim.sweep(CAMPAIGN, backend="ray", out=part)
    assert (part / "samples.csv").read_text() == (full / "samples.csv").read_text()
