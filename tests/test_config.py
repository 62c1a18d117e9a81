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
