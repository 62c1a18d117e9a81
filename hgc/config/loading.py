"""The whole config (one section per stage), loading from YAML, dotted overrides."""

from __future__ import annotations

import typing
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError

from hgc.config.base import SECTION_KEYS, ConfigError, _config_error, _Frozen, _require
from hgc.config.evaluate import EvaluateConfig
from hgc.config.evaluator import EvaluatorConfig
from hgc.config.grasps import GraspsConfig
from hgc.config.model import ModelConfig
from hgc.config.objects import ObjectsConfig
from hgc.config.run import HandConfig, RunConfig
from hgc.config.scenes import ScenesConfig
from hgc.config.train import TrainConfig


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
    evaluator: EvaluatorConfig = Field(default_factory=EvaluatorConfig)

    def to_dict(self) -> dict[str, Any]:
        """Plain YAML/JSON values (tuples as lists): what checkpoints and MLflow store."""
        return self.model_dump(mode="json")


SECTION_KEYS.update({f.annotation: name for name, f in Config.model_fields.items()})


def _validate(tree: dict[str, Any]) -> Config:
    try:
        return Config.model_validate(tree)
    except ValidationError as e:
        raise _config_error(e, Config, "") from None


def apply_override(tree: dict[str, Any], assignment: str) -> None:
    """Apply one ``dotted.key=value`` assignment (value in YAML syntax) to a plain dict tree."""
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
    node = tree
    for p in parts[:-1]:
        nxt = node.setdefault(p, {})
        _require(isinstance(nxt, dict), key, f"{p!r} is a value, not a section")
        node = nxt
    node[parts[-1]] = value


def load_config(path: str | Path | None = None, overrides: typing.Iterable[str] = ()) -> Config:
    """Load a config file (or the built-in defaults when ``path`` is None) and apply overrides.

    Raises:
        ConfigError: the file is missing or not a mapping, or a key or value is bad; the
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
    for o in overrides:
        apply_override(tree, o)
    return _validate(tree)


def section_name(section_type: type) -> str:
    """The key of a section class in :class:`Config` (``ObjectsConfig`` -> ``"objects"``)."""
    return SECTION_KEYS[section_type]


def config_from_dict(tree: dict[str, Any]) -> Config:
    """A :class:`Config` from a plain tree (``Config.to_dict()``, e.g. stored in a checkpoint)."""
    return _validate(tree)
