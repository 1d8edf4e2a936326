"""Every kind of every family of the scenario schema (auvtrack.scenarios.kinds), found from the
unions the schema holds, so that a new kind (or family) is checked without a new test: its table
round-trips, a key of another kind and a required key left out give the family's one-line
errors, a table without the selector is the family's default kind."""

from __future__ import annotations

import typing

import pytest
from pydantic import BaseModel, TypeAdapter, ValidationError

from auvtrack.control.robust_laws import LAW_OPTIONS
from auvtrack.scenarios.config import AdaptationConfig, Scenario
from auvtrack.scenarios.kinds import Kind, kinds, members, union


def _families(model: type[BaseModel], seen: dict | None = None) -> dict[type[Kind], str]:
    """The family roots in ``model``'s fields (and its sections'), with a field naming each."""
    seen = {} if seen is None else seen
    for name, field in model.model_fields.items():
        found = members(field.annotation)
        if found:
            seen.setdefault(found[0].root(), name)
        for arg in (field.annotation, *typing.get_args(field.annotation)):
            if isinstance(arg, type) and issubclass(arg, BaseModel) and not issubclass(arg, Kind):
                _families(arg, seen)
    return seen


FAMILIES = _families(Scenario)
KINDS = [k for root in FAMILIES for k in members(union(root))]


def test_the_schema_holds_the_families():
    # guards against a walk that finds nothing
    assert {r.family for r in FAMILIES} == {"trajectory", "faults", "controller.guidance",
                                             "controller.adaptation", "current"}
    assert len(KINDS) >= 20
    for root in FAMILIES:
        assert members(union(root)) == list(kinds(root).values())


def _example(kind: type[Kind]) -> dict:
    """The kind's table: each key with declared examples at its first (every key it requires
    has some)."""
    fields = kind.model_fields
    missing = [k for k, f in fields.items() if f.is_required() and not f.examples]
    assert not missing, f"{kind.__name__}: give the required keys {missing} examples=[...]"
    return {kind.selector: kind.tag(), **{k: f.examples[0] for k, f in fields.items() if f.examples}}


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: f"{k.root().family}:{k.tag()}")
def test_a_kind_round_trips_through_its_union(kind):
    root = kind.root()
    table = _example(kind)
    made = root.of(**table)
    assert type(made) is kind and getattr(made, kind.selector) == kind.tag()
    dumped = made.model_dump(mode="json")
    assert set(dumped) == set(kind.model_fields)  # its own keys and the family's, no other
    again = root.of(**dumped)
    assert again == made and type(again) is kind
    assert TypeAdapter(union(root)).validate_json(made.model_dump_json()) == made
    # what a saved scenario of an earlier version holds: None for the keys it did not use
    others = {k: None for other in kinds(root).values() for k in other.own_keys()
              if k not in kind.model_fields}
    assert root.of(**dumped, **others) == made


@pytest.mark.parametrize("kind", KINDS, ids=lambda k: f"{k.root().family}:{k.tag()}")
def test_a_key_of_another_kind_and_a_key_left_out(kind):
    root = kind.root()
    table = _example(kind)
    foreign = {}
    for other in kinds(root).values():
        for key in other.own_keys():
            if key not in kind.model_fields and key not in foreign:
                f = other.model_fields[key]
                foreign[key] = f.examples[0] if f.is_required() else f.get_default()
    for key, value in foreign.items():
        if root.foreign == "error":
            with pytest.raises(ValidationError) as exc:
                root.of(**table, **{key: value})
            assert kind.foreign_message(key) in str(exc.value)
        else:  # accepted (a value its own kind takes) and dropped
            assert root.of(**table, **{key: value}) == root.of(**table)
    for key in kind.needs():
        with pytest.raises(ValidationError) as exc:
            root.of(**{k: v for k, v in table.items() if k != key})
        assert kind.needs_message(key) in str(exc.value)


@pytest.mark.parametrize("root", list(FAMILIES), ids=lambda r: r.family)
def test_a_table_without_its_selector_and_an_unknown_kind(root):
    if root.default is not None:
        assert type(root.of()) is kinds(root)[root.default]
    with pytest.raises(ValidationError) as exc:
        root.of(**{root.selector: "no-such-kind"})
    err = exc.value.errors()[0]
    assert err["loc"][-1] == root.selector and err["input"] == "no-such-kind"
    assert all(repr(name) in err["msg"] for name in kinds(root))


def test_each_law_takes_the_options_build_law_takes():
    # the declarations build the laws themselves; build_law (the Python API) must agree
    for name, law in kinds(AdaptationConfig).items():
        own = tuple("base" if k == "robust_base" else k for k in law.own_keys())
        assert set(own) == set(LAW_OPTIONS[name][1]), name
        assert law.builds is LAW_OPTIONS[name][0], name
