"""Kinds: the alternatives of a scenario section, each declared once.

A section that says *which* of several things it is (a path ``kind``, a fault ``kind``, a
guidance ``mode``, an adaptation ``law``, a current ``model``) is a *family* of kinds. Each kind
is one frozen pydantic model, a subclass of its family's root (a subclass of :class:`Kind`), that
carries its own keys with their defaults, its checks and its builder; the selecting key is a
one-value ``Literal``. :func:`union` joins a family's kinds in a discriminated union on that
key, which is what the scenario schema holds. Declaring the class is all the schema needs of a
new kind: the union, the one-line errors and the round-trip test
(``tests/scenarios/test_kinds.py``) find it from the family (a union holds the kinds declared
before it was made: declare a kind beside its family's).

The rules every family shares (messages are the family root's, see :meth:`Kind.foreign_message`
and :meth:`Kind.needs_message`):

* a key of another kind of the family is an error (``foreign = "error"``) or is dropped
  (``foreign = "ignore"``, the families whose keys every kind accepted before they were split);
* a required key of the kind left out is an error naming it;
* ``None`` (what a saved scenario of an earlier version holds for a key it did not use) means
  the key is left out;
* a table that does not name its kind is the family's ``default`` kind (or an error if it has
  none); an unknown kind is an error listing the kinds.

In a validation error's location the union adds the kind's tag, ``"<circle>"``;
:func:`strip_tags` removes it, so that messages name the keys as the file spells them.

Examples
--------
>>> from typing import Literal
>>> from pydantic import TypeAdapter
>>> class Shape(Kind):
...     family = "shape"
...     default = "dot"
...     kind: str
>>> class Dot(Shape):
...     kind: Literal["dot"] = "dot"
>>> class Box(Shape):
...     kind: Literal["box"] = "box"
...     side_m: float
>>> shapes = TypeAdapter(union(Shape))
>>> shapes.validate_python({}), shapes.validate_python({"kind": "box", "side_m": 2})
(Dot(kind='dot'), Box(kind='box', side_m=2.0))
>>> from pydantic import ValidationError
>>> try:
...     shapes.validate_python({"kind": "dot", "side_m": 2})
... except ValidationError as exc:
...     print(strip_tags(exc.errors()[0]["loc"]), exc.errors()[0]["msg"])
() Value error, side_m does not apply to kind 'dot' (its keys: )
>>> [k.__name__ for k in members(union(Shape))]
['Dot', 'Box']
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Tag,
    TypeAdapter,
    ValidationError,
    create_model,
    model_validator,
)

from auvtrack._safe import BOOL_FOR_NUMBER, NoBoolNumbers

__all__ = ["Kind", "default_of", "error_parts", "kinds", "members", "strip_tags", "union"]

#: the kinds of each family root, in the order they were declared
_KINDS: dict[type, dict[str, type]] = {}
_UNIONS: dict[type, Any] = {}  # caches, emptied when a kind is declared
_ADAPTERS: dict[type, TypeAdapter] = {}
_KEYS: dict[type, tuple[str, ...]] = {}
_UNKNOWN = "<?>"


def default_of(cls, name: str) -> Any:
    """The default of field ``name`` of dataclass ``cls``: a schema field that a dataclass also
    declares takes its default from there, so the two cannot drift apart
    (tests/scenarios/test_one_schema.py checks every pair).

    Examples
    --------
    >>> from auvtrack.guidance.outer_loop import GuidanceParams
    >>> default_of(GuidanceParams, "lookahead_m")
    2.0
    """
    (f,) = (f for f in dataclasses.fields(cls) if f.name == name)
    if f.default is dataclasses.MISSING:
        raise TypeError(f"{cls.__name__}.{name} has no plain default")
    return f.default


class Kind(NoBoolNumbers):  # a number field refuses true/false (docs/trust.md)
    """Base of a family of kinds (see the module docstring). A family's root sets ``family``
    (how messages name the section), ``selector`` (the key that names the kind, declared as a
    ``str`` field on the root and as a one-value ``Literal`` on each kind), ``default`` and
    ``foreign``; each kind is a subclass whose selector is a one-value ``Literal``.

    Examples
    --------
    >>> from auvtrack.scenarios.trajectory import LineConfig, TrajectoryConfig
    >>> LineConfig.root() is TrajectoryConfig, LineConfig.tag(), LineConfig.own_keys()
    (True, 'line', ('start_north_m', 'start_east_m', 'heading_deg', 'length_m'))
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)

    family: ClassVar[str] = ""
    selector: ClassVar[str] = "kind"
    default: ClassVar[str | None] = None
    foreign: ClassVar[Literal["error", "ignore"]] = "error"
    #: the class the kind becomes, if any: a key both declare takes its default from there
    #: (``default_of``; tests/scenarios/test_one_schema.py checks every kind that sets it)
    builds: ClassVar[type | None] = None

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        super().__pydantic_init_subclass__(**kwargs)
        if "family" in cls.__dict__:
            _KINDS[cls] = {}
            return
        tag = cls.tag()
        if tag is None:
            return  # a part shared by several kinds, not a kind
        kinds_ = _KINDS[cls.root()]
        if tag in kinds_:
            raise TypeError(f"{cls.__name__}: {cls.root().__name__} already has the kind "
                            f"{tag!r} ({kinds_[tag].__name__})")
        kinds_[tag] = cls
        for cache in (_UNIONS, _ADAPTERS, _KEYS):
            cache.pop(cls.root(), None)

    @classmethod
    def root(cls) -> type[Kind]:
        """The family's root class."""
        for c in cls.__mro__:
            if "family" in c.__dict__:
                return c
        raise TypeError(f"{cls.__name__} belongs to no family (no class of its bases sets "
                        "`family`)")

    @classmethod
    def tag(cls) -> str | None:
        """The kind's name (its selector's value); None for the root or a shared part."""
        field = cls.model_fields.get(cls.selector)
        if field is None or typing.get_origin(field.annotation) is not Literal:
            return None
        args = typing.get_args(field.annotation)
        return args[0] if len(args) == 1 else None

    @classmethod
    def own_keys(cls) -> tuple[str, ...]:
        """The kind's own keys (those its family's root does not declare), in order."""
        common = cls.root().model_fields
        return tuple(k for k in cls.model_fields if k not in common)

    @classmethod
    def needs(cls) -> tuple[str, ...]:
        """The kind's own keys a table must give (no default)."""
        return tuple(k for k in cls.own_keys() if cls.model_fields[k].is_required())

    @classmethod
    def foreign_message(cls, key: str) -> str:
        """The error for ``key``, a key of another kind of the family."""
        return (f"{key} does not apply to {cls.selector} {cls.tag()!r} (its keys: "
                f"{', '.join(cls.own_keys())})")

    @classmethod
    def needs_message(cls, key: str) -> str:
        """The error for ``key``, a required key of this kind, left out."""
        return f"{cls.selector} {cls.tag()!r} needs {key}"

    @classmethod
    def of(cls, **data: Any) -> Kind:
        """The kind of the family of ``cls`` that ``data`` names, validated (a pydantic
        ``ValidationError``, a ``ValueError``, if it does not validate)."""
        return _adapter(cls.root()).validate_python(data)

    @model_validator(mode="before")
    @classmethod
    def _keys_of_the_kind(cls, data: Any) -> Any:
        if not isinstance(data, dict) or cls.tag() is None:
            return data
        own = cls.model_fields
        needs = cls.needs()
        out = {k: v for k, v in data.items() if v is not None}
        for key in _family_keys(cls.root()):
            if key in own:
                if key in needs and out.get(key) is None:
                    raise ValueError(cls.needs_message(key))
            elif key in out:
                if cls.foreign == "error":
                    raise ValueError(cls.foreign_message(key))
                _check_as_its_kind_would(cls.root(), key, out.pop(key))
        return out


def _check_as_its_kind_would(root: type[Kind], key: str, value: Any) -> None:
    """A key of another kind that is dropped (``foreign = "ignore"``) still has to be a value
    its kind would take."""
    owner = next(k for k in _KINDS[root].values() if key in k.own_keys())
    field = owner.model_fields[key]
    try:
        TypeAdapter(Annotated[field.annotation, field]).validate_python(value)
    except ValidationError as exc:
        msg = exc.errors()[0]["msg"].removeprefix("Value error, ")
        raise ValueError(f"{key}={value!r}: {msg}") from None


def kinds(root: type[Kind]) -> dict[str, type[Kind]]:
    """The kinds of the family ``root``, by name, in the order they were declared.

    Examples
    --------
    >>> from auvtrack.scenarios.trajectory import TrajectoryConfig
    >>> list(kinds(TrajectoryConfig))[:3]
    ['circle', 'line', 'waypoints']
    """
    return dict(_KINDS[root])


def _family_keys(root: type[Kind]) -> tuple[str, ...]:
    """Every kind's own keys, kind by kind in the order they were declared."""
    got = _KEYS.get(root)
    if got is None:
        keys: dict[str, None] = {}
        for k in _KINDS[root].values():
            keys.update(dict.fromkeys(k.own_keys()))
        got = _KEYS[root] = tuple(keys)
    return got


def union(root: type[Kind]):
    """The discriminated union of the kinds of ``root`` on its selector (the annotation a
    scenario section uses). A table without the selector is the ``default`` kind; an unknown
    kind goes to a model that only checks the selector, so that the error is the list of the
    kinds at the selector's location."""
    got = _UNIONS.get(root)
    if got is not None:
        return got
    kinds_ = _KINDS[root]
    if not kinds_:
        raise TypeError(f"{root.__name__} has no kinds")
    sel, default = root.selector, root.default
    unknown = create_model(f"{root.__name__}Choice",
                           __config__=ConfigDict(extra="ignore", frozen=True),
                           **{sel: (Literal[tuple(kinds_)], ...)})

    def pick(v: Any) -> str:
        if isinstance(v, dict):
            name = v.get(sel)
            name = default if name is None else name
        elif isinstance(v, BaseModel):
            name = getattr(v, sel, None)
        else:
            name = default  # not a table: the default kind says so (or the choice, if none)
        return f"<{name}>" if isinstance(name, str) and name in kinds_ else _UNKNOWN

    arms = tuple(Annotated[k, Tag(f"<{name}>")] for name, k in kinds_.items())
    got = Annotated[Union[(*arms, Annotated[unknown, Tag(_UNKNOWN)])],  # noqa: UP007
                    Discriminator(pick)]
    _UNIONS[root] = got
    return got


def members(annotation) -> list[type[Kind]]:
    """The kinds in a type made with :func:`union` (a union, or a list of one; none if there
    is no union in it), in the order they were declared.

    Examples
    --------
    >>> from auvtrack.scenarios.trajectory import PathConfig
    >>> [k.tag() for k in members(PathConfig)][:2]
    ['circle', 'line']
    """
    out: list[type[Kind]] = []

    def walk(a) -> None:
        if isinstance(a, type) and issubclass(a, Kind):
            if a.tag() is not None and a not in out:
                out.append(a)
            return
        for arg in typing.get_args(a):
            walk(arg)

    walk(annotation)
    return out


def _adapter(root: type[Kind]) -> TypeAdapter:
    got = _ADAPTERS.get(root)
    if got is None:
        got = _ADAPTERS[root] = TypeAdapter(union(root))
    return got


def strip_tags(loc: tuple) -> tuple:
    """A validation error's location without the kinds' tags the unions put in it.

    Examples
    --------
    >>> strip_tags(("faults", 0, "<rudder-jam>", "angle_deg"))
    ('faults', 0, 'angle_deg')
    """
    return tuple(p for p in loc if not (isinstance(p, str) and p.startswith("<")
                                        and p.endswith(">")))


def error_parts(exc: ValidationError) -> list[str]:
    """One short text per error of ``exc``: ``key=value: what was expected`` (the key dotted,
    as the file spells it), ``key: ...`` for a table, ``unknown key 'key'``.

    Examples
    --------
    >>> from auvtrack.scenarios.trajectory import TrajectoryConfig
    >>> try:
    ...     TrajectoryConfig.of(kind="line", length_m=-1.0, bogus=1)
    ... except ValidationError as exc:
    ...     error_parts(exc)
    ['length_m=-1.0: Input should be greater than 0', "unknown key 'bogus'"]
    """
    parts = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in strip_tags(err["loc"])) or "(top level)"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "model_type":  # a value where a section belongs
            msg = f"expected a table (the [{loc}] section), not a value"
        if err["type"] == "extra_forbidden":
            parts.append(f"unknown key {loc!r}")
        elif err["type"] == BOOL_FOR_NUMBER:  # the message names the field below loc
            parts.append(msg if loc == "(top level)" else f"{loc}.{msg}")
        elif "input" in err and err["type"] not in ("missing",) and not isinstance(
                err["input"], dict):
            parts.append(f"{loc}={err['input']!r}: {msg}")
        else:
            parts.append(f"{loc}: {msg}")
    return parts
