"""`rotorsim.sweep` on the local backend and on a local Ray instance: the same
samples.csv, and a resumed Ray campaign that skips the finished pairs."""

import os
import shutil
import signal
import subprocess
import threading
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


def test_ctrl_c_stops_a_ray_sweep_naming_its_folder_and_resume_true(tmp_path, local_ray):
    """The local backend's KeyboardInterrupt names the folder and resume=True; the
    Ray backend's said nothing. The same call with resume=True finishes the
    campaign as an uninterrupted run does."""
    out = tmp_path / "s"
    stop = threading.Event()

    def ctrl_c_after_the_first_row():
        # SIGINT once a chunk has reached samples.csv (Ray's workers take a few
        # seconds to start), or after 60 s
        deadline = time.monotonic() + 60.0
        while not stop.is_set() and time.monotonic() < deadline:
            f = out / "samples.csv"
            if f.exists() and f.read_text().count("\n") > 1:
                break
            time.sleep(0.05)
        if not stop.is_set():
            os.kill(os.getpid(), signal.SIGINT)

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    watcher = threading.Thread(target=ctrl_c_after_the_first_row)
    watcher.start()
    try:
        # 40 samples x the campaign's 11 controllers, a pair per task: about 12
        # CPU-seconds of flights
        with pytest.raises(KeyboardInterrupt, match=r"resume=True") as e:
            rotorsim.sweep("robustness", backend="ray", samples=40, out=out, chunk_size=1)
    finally:
        stop.set()
        watcher.join()
        signal.signal(signal.SIGINT, previous)
    assert str(out) in str(e.value)
    done = (out / "samples.csv").read_text().count("\n") - 1
    rotorsim.sweep("robustness", backend="ray", samples=40, out=out, resume=True)
    rows = (out / "samples.csv").read_text().count("\n") - 1
    assert done < rows and rows % 40 == 0


def test_the_default_ray_chunk_is_at_most_64_pairs():
    from rotorsim import _ray

    assert _ray.default_chunk_size(24, 2) == 3
    assert _ray.default_chunk_size(110_000, 2) == 64
    assert _ray.default_chunk_size(1, 0) == 1


def test_resume_without_out_is_refused():
    with pytest.raises(ValueError, match=r"resume: needs out="):
        rotorsim.sweep(CAMPAIGN, resume=True)
