"""The installed `hgc` command: its commands, their options and settings, and errors."""

import os
import subprocess
import sys

from hgc.config import load_config

HGC = os.path.join(os.path.dirname(sys.executable), "hgc")


def _hgc(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([HGC, *args], capture_output=True, text=True, timeout=120)


def test_help_lists_every_command_and_its_settings():
    top = _hgc("--help")
    assert top.returncode == 0
    for command in ("run", "objects", "grasps", "scenes", "train", "evaluate", "predict", "replay", "serve",
                    "settings"):
        assert f"\n  {command} " in top.stdout, command
    ev = _hgc("evaluate", "--help")
    assert ev.returncode == 0 and "--friction" in ev.stdout and "--mode" in ev.stdout
    defaults = load_config(None).evaluate
    assert f"evaluate.graspit_steps = {defaults.graspit_steps}" in ev.stdout  # the settings with their defaults
    assert "train.epochs" not in ev.stdout  # only the sections the command reads
    assert "usage: hgc evaluate" in ev.stdout


def test_settings_and_errors():
    out = _hgc("settings", "grasps")
    assert out.returncode == 0
    assert out.stdout.split("\n")[0].startswith("  grasps.") and f"grasps.angles = {load_config(None).grasps.angles}" \
        in out.stdout
    bad = _hgc("settings", "nosuch")
    assert bad.returncode == 2 and "sections:" in bad.stderr
    unknown = _hgc("fly")
    assert unknown.returncode == 2 and "no command 'fly'" in unknown.stderr
    failing = _hgc("evaluate", "--mode", "sideways", "--data-dir", "/nonexistent")  # one line, the command named
    lines = failing.stderr.strip().splitlines()
    assert failing.returncode == 1 and len(lines) == 1 and lines[0].startswith("hgc evaluate: failed:"), failing.stderr
