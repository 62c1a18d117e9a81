"""Config loading: files, dotted overrides, and errors that name the key."""

import subprocess
import sys

import pytest

from hgc.config import ConfigError, load_config


@pytest.mark.parametrize("name", ["smoke", "paper", "ship"])
def test_shipped_configs_load_and_change_what_they_say(repo_root, name):
    """Every key a shipped config sets is taken as written (none ignored or silently coerced)."""
    import yaml

    tree = yaml.safe_load((repo_root / "conf" / f"{name}.yaml").read_text())
    cfg = load_config(repo_root / "conf" / f"{name}.yaml").to_dict()
    for section, values in tree.items():
        for key, value in values.items():
            assert cfg[section][key] == value, f"conf/{name}.yaml: {section}.{key}"


def test_default_yaml_is_the_built_in_defaults_key_for_key(repo_root):
    """One source per default: conf/default.yaml spells out the code's defaults, every key of
    every section, so a key left out of a YAML means what the default config says."""
    import yaml

    tree = yaml.safe_load((repo_root / "conf" / "default.yaml").read_text())
    built_in = load_config(None).to_dict()
    assert set(tree) == set(built_in)
    for section, values in built_in.items():
        assert set(tree[section]) == set(values), f"conf/default.yaml: section {section} is incomplete"
        for key, value in values.items():
            written = tree[section][key]
            assert written == value or (isinstance(value, list) and list(written) == value), \
                f"conf/default.yaml: {section}.{key} = {written!r}, the code's default is {value!r}"


def test_paper_scale_has_at_least_179_objects(repo_root):
    assert load_config(repo_root / "conf" / "paper.yaml").objects.num_objects >= 179


def test_large_run_meets_its_object_counts_and_labels_with_the_fast_executions(repo_root):
    from hgc.objects.plan import plan_library

    cfg = load_config(repo_root / "conf" / "large.yaml")
    specs = plan_library(cfg, cfg.run.seed)
    assert sum(s.split == "train" for s in specs) >= 150 and sum(s.split == "test" for s in specs) >= 20
    assert cfg.objects.masses == "household" and cfg.scenes.execution == "fast"


def test_dotted_override(repo_root):
    cfg = load_config(repo_root / "conf" / "smoke.yaml", ["grasps.points_per_object=64", "grasps.depths=[0.01]"])
    assert cfg.grasps.points_per_object == 64 and cfg.grasps.depths == (0.01,)


@pytest.mark.parametrize("override, key", [
    ("objects.num_objectz=3", "objects.num_objectz"),
    ("grasps.points_per_object=many", "grasps.points_per_object"),
    ("grasps.points_per_object=0", "grasps.points_per_object"),
    ("objects.decomposition=magic", "objects.decomposition"),
    ("objects.families=[box, spaceship]", "objects.families"),
    ("nosection.key=1", "nosection"),
    ("run.seed", "run.seed"),
])
def test_bad_values_name_the_key(override, key):
    with pytest.raises(ConfigError) as e:
        load_config(None, [override])
    assert str(e.value).startswith(key)


def test_bad_file_is_named(tmp_path):
    p = tmp_path / "x.yaml"
    p.write_text("- a list\n")
    with pytest.raises(ConfigError, match="x.yaml"):
        load_config(p)
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "missing.yaml")


def test_hgc_never_imports_prefect(repo_root):
    code = ("import sys, pkgutil, importlib, hgc\n"
            "for m in pkgutil.walk_packages(hgc.__path__, 'hgc.'):\n"
            "    if not m.name.endswith('__main__'): importlib.import_module(m.name)\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] == 'prefect')\n"
            "assert not bad, f'hgc imports prefect: {bad[:3]}'\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=repo_root, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]


def test_fixed_length_pairs_are_checked():
    assert load_config(None, ["scenes.camera_distance=[0.5, 0.9]"]).scenes.camera_distance == (0.5, 0.9)
    with pytest.raises(ConfigError, match=r"^scenes.camera_distance: expected 2 values"):
        load_config(None, ["scenes.camera_distance=[0.5, 0.9, 1.0]"])
    with pytest.raises(ConfigError, match=r"^scenes.drop_height"):
        load_config(None, ["scenes.drop_height=[0.3, 0.1]"])


def test_configs_are_typed_models_with_the_same_errors():
    """Pydantic models: a JSON round trip gives the same config, direct construction and
    ``replace`` check like the loader, and the JSON schema (what Prefect's deployment form and
    ``--param`` checks use) carries the types and choices."""
    from hgc.config import Config, ObjectsConfig

    cfg = load_config(None, ["scenes.layout=structured"])
    assert Config.model_validate_json(cfg.model_dump_json()) == cfg and hash(cfg) == hash(cfg.replace())
    with pytest.raises(ConfigError, match=r"^objects.num_objects: input should be greater than or equal to 0, got -1"):
        ObjectsConfig(num_objects=-1)
    with pytest.raises(ConfigError, match=r"^scenes.pile_extent: must be >= 0.05 m"):
        cfg.scenes.replace(pile_extent=0.9)
    with pytest.raises(ConfigError, match=r"^train.epochs: input should be a valid integer"):
        load_config(None, ["train.epochs=[1]"])
    schema = Config.model_json_schema()["$defs"]
    assert schema["ObjectsConfig"]["properties"]["decomposition"]["enum"] == ["coacd", "vhacd", "hull"]
    pair = schema["ScenesConfig"]["properties"]["camera_distance"]
    assert pair["minItems"] == pair["maxItems"] == 2 and schema["RunConfig"]["additionalProperties"] is False


# the evaluate section split into evaluate, selection and segmentation: old keys work for one release


def test_moved_keys_are_the_selection_and_segmentation_sections():
    """MOVED_KEYS names every field of the two new sections, each once, under its old evaluate key,
    and none that evaluate still has."""
    from hgc.config import MOVED_KEYS, EvaluateConfig, SegmentationConfig, SelectionConfig

    assert {old for old, _ in MOVED_KEYS} == {"evaluate"}
    assert {new for new in MOVED_KEYS.values()} == {("selection", k) for k in SelectionConfig.model_fields} | \
        {("segmentation", k) for k in SegmentationConfig.model_fields}
    assert all(old[1] == new[1] for old, new in MOVED_KEYS.items())
    assert not {k for _, k in MOVED_KEYS} & set(EvaluateConfig.model_fields)
    assert set(EvaluateConfig.model_fields) == {"scenes", "mode", "friction", "segmentation", "graspit_proposals",
                                                "graspit_steps", "clearing_scenes", "clearing_counts", "pictures",
                                                "replays"}


def _moved_warnings(record) -> list[str]:
    return [str(w.message) for w in record if issubclass(w.category, FutureWarning)]


def test_an_old_key_in_a_file_moves_with_one_warning_naming_the_new_key(tmp_path):
    p = tmp_path / "old.yaml"
    p.write_text("evaluate:\n  mode: placed\n  ranker: score\n  type_weights: [1, 2, 1, 1, 1]\n"
                 "  cluster_split: 0.2\n")
    with pytest.warns(FutureWarning) as record:
        cfg = load_config(p, ["evaluate.ranker=score"])  # the same old key again: still one warning
    assert cfg.evaluate.mode == "placed" and cfg.selection.ranker == "score"
    assert cfg.selection.type_weights == (1.0, 2.0, 1.0, 1.0, 1.0) and cfg.segmentation.cluster_split == 0.2
    assert sorted(_moved_warnings(record)) == [
        "evaluate.cluster_split is now segmentation.cluster_split; the old key works until the next release",
        "evaluate.ranker is now selection.ranker; the old key works until the next release",
        "evaluate.type_weights is now selection.type_weights; the old key works until the next release"]
    assert cfg == load_config(None, ["evaluate.mode=placed", "selection.ranker=score",
                                     "selection.type_weights=[1, 2, 1, 1, 1]", "segmentation.cluster_split=0.2"])


def test_an_old_key_in_an_override_beats_the_files_new_one(repo_root):
    with pytest.warns(FutureWarning) as record:
        cfg = load_config(repo_root / "conf" / "default.yaml", ["evaluate.ranker=score", "evaluate.min_score=0",
                                                                "evaluate.table_distance=0.01"])
    assert cfg.selection.ranker == "score" and cfg.selection.min_score == 0.0
    assert cfg.segmentation.table_distance == 0.01
    assert _moved_warnings(record) == [
        "evaluate.ranker is now selection.ranker; the old key works until the next release",
        "evaluate.min_score is now selection.min_score; the old key works until the next release",
        "evaluate.table_distance is now segmentation.table_distance; the old key works until the next release"]


def test_a_stored_config_of_old_keys_moves_silently(repo_root):
    """A checkpoint's or provenance file's config written before the split (the shipped
    hgc-net.json) loads without a warning, its settings in the new sections."""
    import json
    import warnings

    from hgc.config import Config, config_from_dict

    stored = json.loads((repo_root / "hgc" / "model" / "shipped" / "hgc-net.json").read_text())["config"]
    assert "ranker" in stored["evaluate"] and "selection" not in stored
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cfg = config_from_dict(stored)
        direct = Config.model_validate(stored)  # a Prefect parameter: the same, also silent
    assert cfg == direct
    assert cfg.selection.ranker == stored["evaluate"]["ranker"]
    assert cfg.selection.per_object == stored["evaluate"]["per_object"]
    assert cfg.segmentation.cluster_split == stored["evaluate"]["cluster_split"]
    assert cfg.evaluate.mode == stored["evaluate"]["mode"]
    assert stored["evaluate"]["ranker"]  # the stored tree is left as it was

    old = Config().to_dict()  # today's defaults written the old way
    for section in ("selection", "segmentation"):
        old["evaluate"].update(old.pop(section))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert config_from_dict(old) == Config()


def test_old_and_new_key_with_different_values_name_both(tmp_path):
    from hgc.config import config_from_dict

    p = tmp_path / "both.yaml"
    p.write_text("evaluate:\n  ranker: score\nselection:\n  ranker: evaluator\n")
    with pytest.raises(ConfigError) as e:  # an error, not the warning
        load_config(p)
    assert str(e.value).startswith("selection.ranker:") and "evaluate.ranker" in str(e.value)
    with pytest.warns(FutureWarning), pytest.raises(ConfigError, match=r"^selection.ranker: .*evaluate.ranker"):
        load_config(None, ["evaluate.ranker=score", "selection.ranker=evaluator"])
    with pytest.warns(FutureWarning), pytest.raises(ConfigError, match=r"^segmentation.cluster_split: .*evaluate"):
        load_config(None, ["segmentation.cluster_split=0.2", "evaluate.cluster_split=0.1"])
    with pytest.raises(ConfigError, match=r"^selection.per_object: .*evaluate.per_object"):
        config_from_dict({"evaluate": {"per_object": 3}, "selection": {"per_object": 2}})
    p.write_text("evaluate:\n  ranker: score\nselection:\n  ranker: score\n")  # the same value twice: fine
    with pytest.warns(FutureWarning):
        assert load_config(p).selection.ranker == "score"


def test_the_new_sections_check_their_values_under_their_own_keys():
    with pytest.raises(ConfigError, match=r"^selection.type_weights: must all be > 0"):
        load_config(None, ["selection.type_weights=[0, 1, 1, 1, 1]"])
    with pytest.warns(FutureWarning), pytest.raises(ConfigError, match=r"^selection.type_weights: must all be > 0"):
        load_config(None, ["evaluate.type_weights=[0, 1, 1, 1, 1]"])
    with pytest.raises(ConfigError, match=r"^segmentation.cluster_split: must be 0 \(never cut\) or in"):
        load_config(None, ["segmentation.cluster_split=0.01"])
    with pytest.raises(ConfigError, match=r"^evaluate.rankr: unknown setting"):
        load_config(None, ["evaluate.rankr=score"])
