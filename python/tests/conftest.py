"""Shared fixtures: the repository, the mfprc binaries the tests compare with and start (built
by `cargo test --release` or `cargo build --release`; `MFPRC_BIN_DIR` points elsewhere), and
a coordinator with a worker on loopback."""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def binary(name: str) -> Path:
    """The path of an mfprc binary; fails the test with the command that builds it."""
    folder = Path(os.environ.get("MFPRC_BIN_DIR", REPO / "target" / "release"))
    path = folder / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `cargo build --release --bin {name}`")
    return path


def mfprc(*args: str | os.PathLike[str], cwd: Path | None = None, check: bool = True) -> subprocess.CompletedProcess[str]:
    """Runs the `mfprc` command and returns what it printed."""
    done = subprocess.run(
        [str(binary("mfprc")), *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if check and done.returncode != 0:
        raise AssertionError(f"mfprc {' '.join(map(str, args))} exited {done.returncode}: {done.stderr}")
    return done


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@dataclass
class Cluster:
    """A coordinator and a worker started for the tests."""

    address: str
    folder: Path


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    folder = tmp_path_factory.mktemp("cluster")
    addr_file = folder / "addr"
    env = {k: v for k, v in os.environ.items() if not k.startswith("MFPRC_")}
    env["RUST_LOG"] = "info"
    with open(folder / "coordinator.log", "w") as log:
        coordinator = subprocess.Popen(
            [
                str(binary("mfprc-coordinator")),
                "--listen", "127.0.0.1:0",
                "--database", str(folder / "coordinator.sqlite"),
                "--addr-file", str(addr_file),
            ],
            stdout=subprocess.DEVNULL,
            stderr=log,
            env=env,
        )
    worker = None
    try:
        start = time.monotonic()
        while not addr_file.is_file() or not addr_file.read_text():
            assert coordinator.poll() is None, "the coordinator exited: see coordinator.log"
            assert time.monotonic() - start < 30, "the coordinator wrote no address"
            time.sleep(0.02)
        address = "http://" + addr_file.read_text().strip()
        with open(folder / "worker.log", "w") as log:
            worker = subprocess.Popen(
                [
                    str(binary("mfprc-worker")),
                    "--coordinator", address,
                    "--capacity", "2",
                    "--name", "pytest",
                    "--drain-timeout-s", "0",
                ],
                stdout=subprocess.DEVNULL,
                stderr=log,
                env=env,
            )
        yield Cluster(address=address, folder=folder)
    finally:
        for proc in (worker, coordinator):
            if proc is not None:
                proc.terminate()
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    proc.kill()
