"""The installed `hgc` command: its commands, their options and settings, and errors."""

import os
import subprocess
import sys

from hgc.config import load_config

HGC = os.path.join(os.path.dirname(sys.executable), "hgc")


def _hgc(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([HGC, *args], capture_output=True, text=True, timeout=120)


def _in_process(capsys, *args: str) -> subprocess.CompletedProcess:
    """``hgc ARGS`` through the command's own ``main`` in this process (no interpreter start-up);
    for commands that start no flow. ``--help`` exits as argparse does."""
    from flows.hgc_command import main

    try:
        code = main(list(args))
    except SystemExit as e:
        code = e.code
    out = capsys.readouterr()
    return subprocess.CompletedProcess(list(args), code, out.out, out.err)


def test_help_lists_every_command_and_its_settings(capsys):
    top = _hgc("--help")  # the installed entry point
    assert top.returncode == 0
    for command in ("run", "objects", "grasps", "scenes", "train", "evaluate", "predict", "replay", "serve",
                    "settings"):
        assert f"\n  {command} " in top.stdout, command
    ev = _in_process(capsys, "evaluate", "--help")
    assert ev.returncode == 0 and "--friction" in ev.stdout and "--mode" in ev.stdout
    defaults = load_config(None).evaluate
    assert f"evaluate.graspit_steps = {defaults.graspit_steps}" in ev.stdout  # the settings with their defaults
    assert "train.epochs" not in ev.stdout  # only the sections the command reads
    assert "usage: hgc evaluate" in ev.stdout


def test_settings_and_errors(capsys):
    out = _in_process(capsys, "settings", "grasps")
    assert out.returncode == 0
    assert out.stdout.split("\n")[0].startswith("  grasps.") and f"grasps.angles = {load_config(None).grasps.angles}" \
        in out.stdout
    bad = _in_process(capsys, "settings", "nosuch")
    assert bad.returncode == 2 and "sections:" in bad.stderr
    unknown = _in_process(capsys, "fly")
    assert unknown.returncode == 2 and "no command 'fly'" in unknown.stderr
    failing = _hgc("evaluate", "--mode", "sideways", "--data-dir", "/nonexistent")  # one line, the command named
    lines = failing.stderr.strip().splitlines()
    assert failing.returncode == 1 and len(lines) == 1 and lines[0].startswith("hgc evaluate: failed:"), failing.stderr


def test_every_setting_is_described_where_it_is_declared():
    """Every field of every section (whatever sections Config has) carries its meaning in its
    ``Field(description=...)``, and ``hgc settings SECTION`` prints each name with it."""
    from flows.hgc_command import settings_lines
    from hgc.config import Config

    for section, field in Config.model_fields.items():
        fields = field.annotation.model_fields
        assert fields, section
        undescribed = [key for key, info in fields.items() if not (info.description or "").strip()]
        assert not undescribed, f"{section}: no description for {', '.join(undescribed)}"
        printed = settings_lines([section])
        for key, info in fields.items():
            assert any(f"{section}.{key} = " in line and info.description in line for line in printed), \
                f"hgc settings {section}: {section}.{key} is not printed with its description"
