"""Shared fixtures: the `waldo` command line built by `cargo test`, and a simulated set
made by it, so that every Python function can be checked against the command's output
on the same inputs."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"


def waldo_binary() -> Path:
    path = Path(os.environ.get("WALDO_BIN", ROOT / "target" / "debug" / "waldo"))
    if not path.exists():
        pytest.fail(f"{path}: no waldo binary; build it (cargo build -p waldo) or set WALDO_BIN")
    return path


class Cli:
    """Runs the command line; `json` parses its one document, `error` its last line."""

    def __init__(self, binary: Path):
        self.binary = binary

    def run(self, *args, check=True):
        p = subprocess.run([str(self.binary), *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"waldo {' '.join(map(str, args))} failed: {p.stderr}")
        return p

    def json(self, *args):
        return json.loads(self.run(*args, "--json").stdout)

    def error(self, *args):
        """The one-line error of a failing command, without `error: `."""
        p = self.run(*args, check=False)
        assert p.returncode != 0, f"waldo {' '.join(map(str, args))} succeeded"
        line = p.stderr.strip().splitlines()[-1]
        assert line.startswith("error: "), line
        return line[len("error: "):]


@pytest.fixture(scope="session")
def cli():
    return Cli(waldo_binary())


@pytest.fixture(scope="session")
def sim(cli, tmp_path_factory):
    """A simulated set of the ideal wearer (seed 3), with a calibrated profile and the
    slide demonstration tracked, planned and executed by the command line."""
    d = tmp_path_factory.mktemp("sim")
    cli.run("simulate", "--out", d / "set", "--seed", 3, "--wearer", "ideal")
    s = d / "set"
    # A shorter demonstration keeps the Python side quick in a debug build.
    lines = (s / "demo_slide.csv").read_text().splitlines(keepends=True)
    (d / "slide.csv").write_text("".join(lines[:201]))
    return d


def csv_rows(path: Path):
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    return header, [l.split(",") for l in lines[1:] if l.strip()]
