"""The whole config (one section per stage), loading from YAML, dotted overrides, and the keys
that moved to another section (:data:`MOVED_KEYS`), still read for one release."""

from __future__ import annotations

import typing
import warnings
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, Field, ValidationError, model_validator

from hgc.config.base import SECTION_KEYS, ConfigError, _config_error, _Frozen, _require
from hgc.config.evaluate import EvaluateConfig
from hgc.config.evaluator import EvaluatorConfig
from hgc.config.grasps import GraspsConfig
from hgc.config.model import ModelConfig
from hgc.config.objects import ObjectsConfig
from hgc.config.run import HandConfig, RunConfig
from hgc.config.scenes import ScenesConfig
from hgc.config.segmentation import SegmentationConfig
from hgc.config.selection import SelectionConfig
from hgc.config.train import TrainConfig

# Keys that moved, (old section, key) -> (new section, key). A tree that still has an old key
# (a YAML file, a --set override, a checkpoint's stored config) gets it moved to its new place
# before validation: files and overrides with a FutureWarning naming the new key, stored
# configs silently. Kept for one release after the move.
MOVED_KEYS: dict[tuple[str, str], tuple[str, str]] = {
    # the evaluate section split (the grasp selection hgc predict and the evaluation share)
    ("evaluate", "per_object"): ("selection", "per_object"),
    ("evaluate", "pregrasp_check"): ("selection", "pregrasp_check"),
    ("evaluate", "pregrasp_clearance"): ("selection", "pregrasp_clearance"),
    ("evaluate", "sweep_check"): ("selection", "sweep_check"),
    ("evaluate", "sweep_clearance"): ("selection", "sweep_clearance"),
    ("evaluate", "depth_offset"): ("selection", "depth_offset"),
    ("evaluate", "type_weights"): ("selection", "type_weights"),
    ("evaluate", "min_score"): ("selection", "min_score"),
    ("evaluate", "max_candidates"): ("selection", "max_candidates"),
    ("evaluate", "top_bins"): ("selection", "top_bins"),
    ("evaluate", "joint_head"): ("selection", "joint_head"),
    ("evaluate", "candidates"): ("selection", "candidates"),
    ("evaluate", "sampler_per_object"): ("selection", "sampler_per_object"),
    ("evaluate", "ranker"): ("selection", "ranker"),
    ("evaluate", "evaluator_checkpoint"): ("selection", "evaluator_checkpoint"),
    ("evaluate", "rank_per_object"): ("selection", "rank_per_object"),
    ("evaluate", "rank_fallback"): ("selection", "rank_fallback"),
    ("evaluate", "type_bias"): ("selection", "type_bias"),
    ("evaluate", "refine_samples"): ("selection", "refine_samples"),
    ("evaluate", "refine_inplane"): ("selection", "refine_inplane"),
    ("evaluate", "refine_top"): ("selection", "refine_top"),
    ("evaluate", "refine_shift"): ("selection", "refine_shift"),
    ("evaluate", "refine_turn_deg"): ("selection", "refine_turn_deg"),
    # ... and how objects are found in a cloud
    ("evaluate", "table_distance"): ("segmentation", "table_distance"),
    ("evaluate", "cluster_radius"): ("segmentation", "cluster_radius"),
    ("evaluate", "cluster_split"): ("segmentation", "cluster_split"),
}


def _dotted_key(section: str, key: str) -> str:
    return f"{section}.{key}"


def _plain(value: Any) -> Any:
    """Tuples as lists, for comparing a YAML value with a stored one."""
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _clash(old: str, new: str, old_value: Any, new_value: Any) -> ConfigError:
    return ConfigError(f"{new}: given both as {new} ({new_value!r}) and as its old key {old} ({old_value!r}); "
                       f"keep {new} only")


def _warn_moved(old: str, new: str, warned: set[str] | None) -> None:
    if warned is None or old in warned:
        return
    warned.add(old)
    warnings.warn(f"{old} is now {new}; the old key works until the next release", FutureWarning, stacklevel=4)


def move_old_keys(tree: dict[str, Any], warned: set[str] | None = None) -> dict[str, Any]:
    """``tree`` with every old key of :data:`MOVED_KEYS` moved to its new place (a new dict; the
    given one is left as it is).

    Args: warned: a set to warn by: a ``FutureWarning`` naming the new key for every old key
        not in it yet (then added); None = move silently (a stored config).
    Raises: ConfigError naming both keys when the old and the new key are both given, with
        different values.
    """
    found = [(old, new) for old, new in MOVED_KEYS.items()
             if isinstance(tree.get(old[0]), dict) and old[1] in tree[old[0]]]
    if not found:
        return tree
    out = dict(tree)
    for (section, key), (new_section, new_key) in found:
        out[section] = dict(out[section])
        value = out[section].pop(key)
        target = out.get(new_section)
        if isinstance(target, BaseModel):  # a section given as a model: what it was given explicitly
            target = target.model_dump(exclude_unset=True)
        target = dict(target) if isinstance(target, dict) else {}
        old, new = _dotted_key(section, key), _dotted_key(new_section, new_key)
        if new_key in target and _plain(target[new_key]) != _plain(value):
            raise _clash(old, new, value, target[new_key])
        target[new_key] = value
        out[new_section] = target
        _warn_moved(old, new, warned)
    return out


class Config(_Frozen):
    """The whole pipeline's settings, one section per stage."""

    run: RunConfig = Field(default_factory=RunConfig)
    hand: HandConfig = Field(default_factory=HandConfig)
    objects: ObjectsConfig = Field(default_factory=ObjectsConfig)
    grasps: GraspsConfig = Field(default_factory=GraspsConfig)
    scenes: ScenesConfig = Field(default_factory=ScenesConfig)
    model: ModelConfig = Field(default_factory=ModelConfig)
    train: TrainConfig = Field(default_factory=TrainConfig)
    evaluate: EvaluateConfig = Field(default_factory=EvaluateConfig)
    selection: SelectionConfig = Field(default_factory=SelectionConfig)
    segmentation: SegmentationConfig = Field(default_factory=SegmentationConfig)
    evaluator: EvaluatorConfig = Field(default_factory=EvaluatorConfig)

    @model_validator(mode="before")
    @classmethod
    def _old_keys(cls, values: Any) -> Any:
        """Old keys (:data:`MOVED_KEYS`) of a tree validated directly (a Prefect parameter,
        ``Config.model_validate``) moved silently, as :func:`config_from_dict` does."""
        return move_old_keys(values) if isinstance(values, dict) else values

    def to_dict(self) -> dict[str, Any]:
        """Plain YAML/JSON values (tuples as lists): what checkpoints and MLflow store."""
        return self.model_dump(mode="json")


SECTION_KEYS.update({f.annotation: name for name, f in Config.model_fields.items()})


def _validate(tree: dict[str, Any]) -> Config:
    try:
        return Config.model_validate(tree)
    except ValidationError as e:
        raise _config_error(e, Config, "") from None


def _parse_override(assignment: str) -> tuple[str, Any]:
    """(dotted key, value) of one ``dotted.key=value`` assignment (value in YAML syntax)."""
    if "=" not in assignment:
        raise ConfigError(f"{assignment}: an override must look like section.key=value")
    key, raw = assignment.split("=", 1)
    key = key.strip()
    parts = key.split(".")
    _require(all(parts), key, "empty part in dotted key")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as e:
        raise ConfigError(f"{key}: value {raw!r} is not valid YAML ({e.__class__.__name__})") from e
    return key, value


def _set(tree: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node = tree
    for p in parts[:-1]:
        nxt = node.setdefault(p, {})
        _require(isinstance(nxt, dict), key, f"{p!r} is a value, not a section")
        node = nxt
    node[parts[-1]] = value


def apply_override(tree: dict[str, Any], assignment: str) -> None:
    """Apply one ``dotted.key=value`` assignment (value in YAML syntax) to a plain dict tree."""
    _set(tree, *_parse_override(assignment))


def _apply_overrides(tree: dict[str, Any], overrides: typing.Iterable[str], warned: set[str]) -> None:
    """The overrides, each old key (:data:`MOVED_KEYS`) written to its new place with a warning; an
    old and a new key of the same setting given different values raise ConfigError."""
    given: dict[str, tuple[str, Any]] = {}  # new dotted key -> (as given, value)
    for o in overrides:
        key, value = _parse_override(o)
        section, _, rest = key.partition(".")
        name, dot, deeper = rest.partition(".")
        moved = MOVED_KEYS.get((section, name))
        if moved is not None:
            new = _dotted_key(*moved) + dot + deeper
            _warn_moved(_dotted_key(section, name), _dotted_key(*moved), warned)
            as_given, key = key, new
        else:
            as_given = key
        earlier = given.get(key)
        if earlier is not None and earlier[0] != as_given and _plain(earlier[1]) != _plain(value):
            spelled = {as_given: value, earlier[0]: earlier[1]}  # the old and the new spelling
            old = as_given if as_given != key else earlier[0]
            raise _clash(old, key, spelled[old], spelled[key])
        given[key] = (as_given, value)
        _set(tree, key, value)


def load_config(path: str | Path | None = None, overrides: typing.Iterable[str] = ()) -> Config:
    """Load a config file (or the built-in defaults when ``path`` is None) and apply overrides.

    A key that moved (:data:`MOVED_KEYS`, e.g. ``evaluate.ranker``, now ``selection.ranker``)
    still works, in the file or an override, with one ``FutureWarning`` per old key.

    Raises:
        ConfigError: the file is missing or not a mapping, or a key or value is bad, or a moved
            setting is given under its old and its new key with different values; the
            message names the file or the dotted key.
    """
    tree: dict[str, Any] = {}
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"{p}: config file not found")
        try:
            loaded = yaml.safe_load(p.read_text())
        except yaml.YAMLError as e:
            raise ConfigError(f"{p}: not valid YAML: {e}") from e
        if loaded is None:
            loaded = {}
        if not isinstance(loaded, dict):
            raise ConfigError(f"{p}: the top level must be a mapping of sections")
        tree = loaded
    warned: set[str] = set()
    tree = move_old_keys(tree, warned)
    _apply_overrides(tree, overrides, warned)
    return _validate(move_old_keys(tree, warned))  # an override that set a whole old section


def section_name(section_type: type) -> str:
    """The key of a section class in :class:`Config` (``ObjectsConfig`` -> ``"objects"``)."""
    return SECTION_KEYS[section_type]


def config_from_dict(tree: dict[str, Any]) -> Config:
    """A :class:`Config` from a plain tree (``Config.to_dict()``, e.g. stored in a checkpoint);
    the old keys of a tree stored before they moved (:data:`MOVED_KEYS`) moved silently."""
    return _validate(move_old_keys(tree))
