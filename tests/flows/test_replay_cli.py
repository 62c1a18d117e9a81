"""flows.replay's command line on the tiny evaluation of tests/replay_fixture.py: it replays
one attempt and names what to change when it cannot (the replay itself: tests/viz/test_replay.py)."""

import json

import pytest

from flows.options import run_main
from flows.replay import build_parser, main
from tests.replay_fixture import build_evaluation


@pytest.fixture(scope="module")
def evaluation(tmp_path_factory):
    """(results JSON, attempts, store, library, hand) of the tiny evaluation (tests/replay_fixture.py)."""
    return build_evaluation(tmp_path_factory.mktemp("replay"))


def test_cli_replays_and_names_what_to_change(evaluation, tmp_path, capsys):
    results, *_ = evaluation
    gif = tmp_path / "one.gif"
    assert run_main(main, build_parser(), [str(results), "--attempt", "1", "--out", str(gif)], temporary_api=False) == 0
    out = capsys.readouterr().out
    assert "attempt 1: collision (stored: collision; reproduced)" in out and gif.is_file()
    assert run_main(main, build_parser(), [str(results), "--attempt", "2"], temporary_api=False) == 1
    assert "has 2 attempts (0 to 1)" in capsys.readouterr().err
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps({"scene_root": "x", "mode": "approach"}))
    assert run_main(main, build_parser(), [str(bare), "--attempt", "0"], temporary_api=False) == 1
    assert "re-run the evaluation with `python -m flows.evaluate --out" in capsys.readouterr().err
