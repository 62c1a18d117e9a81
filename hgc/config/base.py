"""What every config section shares: frozen, validated models whose errors name the dotted key."""

from __future__ import annotations

import typing
from typing import Any, Self

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

# Section class -> its key in Config ("objects", ...): filled by hgc.config.loading once Config is defined,
# read here to prefix error messages with the section.
SECTION_KEYS: dict[type, str] = {}


class ConfigError(ValueError):
    """A config value that cannot be used; the message begins with the dotted key."""


class _Frozen(BaseModel):
    """Immutable, no unknown keys; construction errors become one :class:`ConfigError`."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    def __init__(self, **values: Any) -> None:
        try:
            super().__init__(**values)
        except ValidationError as e:
            raise _config_error(e, type(self), SECTION_KEYS.get(type(self), "")) from None

    def replace(self, **changes: Any) -> Self:
        """A copy with ``changes`` applied, validated again (``model_copy`` would not validate)."""
        return type(self)(**{**{k: getattr(self, k) for k in type(self).model_fields}, **changes})


class _Section(_Frozen):
    @model_validator(mode="before")
    @classmethod
    def _scalars_to_tuples(cls, values: Any) -> Any:
        """``--set grasps.depths=0.03`` means the one-value tuple ``(0.03,)``."""
        if isinstance(values, dict):
            for name, f in cls.model_fields.items():
                v = values.get(name)
                if typing.get_origin(f.annotation) is tuple and v is not None and not isinstance(v, list | tuple):
                    values = {**values, name: [v]}
        return values


def _require(ok: bool, key: str, message: str) -> None:
    if not ok:
        raise ConfigError(f"{key}: {message}")


def _dotted(prefix: str, loc: tuple) -> str:
    key = prefix
    for part in loc:
        key = f"{key}[{part}]" if isinstance(part, int) else (f"{key}.{part}" if key else str(part))
    return key


def _config_error(e: ValidationError, model: type, prefix: str) -> ConfigError:
    """The first of pydantic's errors as a :class:`ConfigError` that starts with the dotted key."""
    err = e.errors()[0]
    loc, ctx = tuple(err["loc"]), err.get("ctx") or {}
    if isinstance(ctx.get("error"), ConfigError):  # a section's own range check: already keyed
        return ctx["error"]
    key = _dotted(prefix, loc)
    if err["type"] == "extra_forbidden":
        for part in loc[:-1]:  # the model that holds the unknown key
            model = model.model_fields[part].annotation if isinstance(part, str) else model
        where = _dotted(prefix, loc[:-1]) or "the top level"
        return ConfigError(f"{key}: unknown setting; known in {where}: {', '.join(sorted(model.model_fields))}")
    if err["type"] in ("too_long", "too_short"):
        n = ctx.get("max_length") if err["type"] == "too_long" else ctx.get("min_length")
        bound = "" if err["type"] == "too_long" else "at least "
        return ConfigError(f"{key}: expected {bound}{n} values, got {ctx.get('actual_length')}")
    msg = err["msg"]
    return ConfigError(f"{key}: {msg[:1].lower()}{msg[1:]}, got {err['input']!r}")
