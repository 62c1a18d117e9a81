"""hgc.tracking against a real MLflow sqlite store (one per module: creating one takes ~2 s)."""

from pathlib import Path

import mlflow
import pytest
from mlflow import MlflowClient

from hgc.tracking import Tracker, download_model, flatten_params, plot_curves, sanitize_key

# Emitted by MLflow's own SQLAlchemy models on first store use, not by hgc.
pytestmark = pytest.mark.filterwarnings("ignore:The ``noload`` loader strategy:DeprecationWarning")


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> tuple[str, Path]:
    """(tracking URI, folder holding mlflow.db)."""
    root = tmp_path_factory.mktemp("tracking") / "mlruns"
    return f"sqlite:///{root / 'mlflow.db'}", root


def _client(uri: str) -> MlflowClient:
    return MlflowClient(tracking_uri=uri, registry_uri=uri)


def test_params_and_metrics_read_back(store):
    uri, _ = store
    params = {"train": {"lr": 1e-3, "layers": [64, 128], "opt": {"name": "adam"}}, "seed": 0,
              "long": "x" * 10_000, **{f"many.p{i}": i for i in range(150)}}
    with Tracker.start(uri, "params", run_name="p") as tr:
        tr.log_params(params)
        skipped = []
        for step in range(3):
            skipped += tr.log_metrics({"loss": 1.0 / (step + 1), "acc@top1": step,
                                       "grad": float("nan") if step == 1 else 0.5,
                                       "big": float("inf")}, step=step)
    client = _client(uri)
    run = client.get_run(tr.run_id)
    assert run.info.status == "FINISHED"
    p = run.data.params
    assert p["train.lr"] == "0.001" and p["train.layers"] == "[64, 128]" and p["train.opt.name"] == "adam"
    assert p["seed"] == "0" and len(p["long"]) == 6000 and p["many.p149"] == "149"
    history = client.get_metric_history(tr.run_id, "loss")
    assert sorted((m.step, m.value) for m in history) == [(0, 1.0), (1, 0.5), (2, 1.0 / 3)]
    assert sorted(m.step for m in client.get_metric_history(tr.run_id, "grad")) == [0, 2]
    assert client.get_metric_history(tr.run_id, "big") == []
    assert [m.value for m in client.get_metric_history(tr.run_id, "acc_top1")] == [0, 1, 2]
    assert skipped == ["big", "grad", "big", "big"]


def test_keys_and_flattening():
    assert sanitize_key("val/acc@1 (top)") == "val/acc_1 _top_"
    assert sanitize_key("/a//b/./") == "a/b"
    assert flatten_params({"a": {"b": {"c": (1, 2)}}, "d": None}) == {"a.b.c": "(1, 2)", "d": "None"}


def test_artifacts_land_next_to_db(store, tmp_path):
    uri, root = store
    import matplotlib.figure

    ckpt = tmp_path / "model.pt"
    ckpt.write_bytes(b"weights")
    with Tracker.start(uri, "artifacts") as tr:
        assert tr.log_artifact(ckpt, "ckpt") == "ckpt/model.pt"
        tr.log_dict({"a": 1}, "config.yaml")
        tr.log_dict({"a": 1}, "results.json")
        fig = matplotlib.figure.Figure()
        fig.subplots().plot([0, 1])
        tr.log_figure(fig, "fig")
    client = _client(uri)
    assert {a.path for a in client.list_artifacts(tr.run_id)} == {"ckpt", "config.yaml", "results.json", "fig.png"}
    assert [a.path for a in client.list_artifacts(tr.run_id, "ckpt")] == ["ckpt/model.pt"]
    assert client.get_experiment_by_name("artifacts").artifact_location == (root / "artifacts").as_uri()
    run_dir = root / "artifacts" / tr.run_id / "artifacts"
    assert (run_dir / "ckpt" / "model.pt").read_bytes() == b"weights"
    assert (run_dir / "config.yaml").read_text().strip() == "a: 1"
    assert (run_dir / "fig.png").read_bytes()[:4] == b"\x89PNG"


def test_register_twice_and_download(store, tmp_path):
    uri, _ = store
    versions, blobs = [], []
    for i in range(2):
        ckpt = tmp_path / f"run{i}" / "hgc-net.pt"
        ckpt.parent.mkdir()
        ckpt.write_bytes(bytes(range(256)) * (i + 1))
        blobs.append(ckpt.read_bytes())
        with Tracker.start(uri, "register") as tr:
            tr.log_artifact(ckpt, "model")
            versions.append(tr.register_model("model/hgc-net.pt", "hgc-test-net"))
    assert versions == [1, 2]
    got = download_model("models:/hgc-test-net/2", tmp_path / "dl2", tracking_uri=uri)
    assert got.is_file() and got.read_bytes() == blobs[1]
    assert download_model("models:/hgc-test-net/1", tmp_path / "dl1", tracking_uri=uri).read_bytes() == blobs[0]
    assert download_model("models:/hgc-test-net/latest", tmp_path / "dll", tracking_uri=uri).read_bytes() == blobs[1]
    assert tr.download_model(f"runs:/{tr.run_id}/model/hgc-net.pt", tmp_path / "dlr").read_bytes() == blobs[1]
    assert download_model(str(tmp_path / "x.pt"), tmp_path) == tmp_path / "x.pt"
    mvs = _client(uri).search_model_versions("name = 'hgc-test-net'")
    assert sorted(int(v.version) for v in mvs) == [1, 2]
    with Tracker.start(uri, "register") as tr, pytest.raises(FileNotFoundError, match="log_artifact"):
        tr.register_model("model/missing.pt", "hgc-test-net")
    with pytest.raises(LookupError, match="hgc-test-net"):
        download_model("models:/hgc-test-net/7", tmp_path / "dl7", tracking_uri=uri)


def test_exception_marks_run_failed(store):
    uri, _ = store
    with pytest.raises(ZeroDivisionError), Tracker.start(uri, "failing") as tr:
        tr.log_metrics({"loss": 1.0}, step=0)
        1 / 0  # noqa: B018
    assert _client(uri).get_run(tr.run_id).info.status == "FAILED"


def test_resume_appends_to_same_run(store):
    uri, _ = store
    with Tracker.start(uri, "resume", run_name="r") as first:
        first.log_metrics({"loss": 3.0}, step=0)
    with Tracker.start(uri, "resume", run_id=first.run_id, tags={"resumed": True}) as second:
        assert second.run_id == first.run_id
        assert _client(uri).get_run(first.run_id).info.status == "RUNNING"
        second.log_metrics({"loss": 2.0}, step=1)
    client = _client(uri)
    run = client.get_run(first.run_id)
    assert run.info.status == "FINISHED" and run.data.tags["resumed"] == "True"
    assert sorted(m.step for m in client.get_metric_history(first.run_id, "loss")) == [0, 1]
    assert len(client.search_runs([run.info.experiment_id])) == 1
    with pytest.raises(ValueError, match="cannot resume"):
        with Tracker.start(uri, "resume", run_id="0" * 32):
            pass


def test_plot_curves_and_no_global_state(store):
    uri, _ = store
    tracking_before = mlflow.get_tracking_uri()
    with Tracker.start(uri, "curves") as tr:
        for step in range(5):
            tr.log_metrics({"loss/train": 1.0 / (step + 1), "loss/val": 2.0 / (step + 1), "lr": 0.1}, step=step)
    fig = plot_curves(uri, tr.run_id, ["loss", "lr", "missing"])
    axes = fig.get_axes()
    assert len(axes) == 3
    assert sorted(line.get_label() for line in axes[0].get_lines()) == ["loss/train", "loss/val"]
    assert list(axes[0].get_lines()[0].get_xdata()) == [0, 1, 2, 3, 4]
    assert mlflow.active_run() is None and mlflow.get_tracking_uri() == tracking_before


def test_unopenable_uri_names_option(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    for uri in (f"sqlite:///{blocker}/mlflow.db", "nosuchscheme://host/db"):
        with pytest.raises(RuntimeError, match="--tracking-uri") as err:
            with Tracker.start(uri, "x"):
                pass
        assert uri in str(err.value)


def test_default_relative_uri(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with Tracker.start("sqlite:///mlruns/mlflow.db", "relative") as tr:
        tr.log_dict({"ok": True}, "a.json")
    assert (tmp_path / "mlruns" / "mlflow.db").is_file()
    assert (tmp_path / "mlruns" / "artifacts" / tr.run_id / "artifacts" / "a.json").is_file()


@pytest.mark.slow  # ~14 s, four interpreters (the default run's budget)
def test_two_processes_open_a_new_store_at_once(tmp_path):
    """Both first openings of one new sqlite store succeed (its schema is made once, under a lock)."""
    import subprocess
    import sys

    script = ("import sys; from hgc.tracking import Tracker\n"
              "with Tracker.start(sys.argv[1], 'together') as tr:\n"
              "    tr.log_metrics({'x': 1.0}, step=0)\n")
    for round_ in range(2):
        uri = f"sqlite:///{tmp_path / f'r{round_}' / 'mlflow.db'}"
        procs = [subprocess.Popen([sys.executable, "-c", script, uri], stderr=subprocess.PIPE, text=True)
                 for _ in range(2)]
        errors = [p.communicate(timeout=120)[1] for p in procs]
        assert [p.returncode for p in procs] == [0, 0], errors
        runs = _client(uri).search_runs([_client(uri).get_experiment_by_name("together").experiment_id])
        assert len(runs) == 2
