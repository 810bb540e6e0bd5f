"""Parameter dataclasses: one declaration per default, generated Param lists, loading."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pytest

from bt_clutter import registry
from bt_clutter.loader import load_tree
from bt_clutter.nodes.primitive_action import plan_points
from bt_clutter.params import REQUIRED, Param, build_params, group, param, params_of
from bt_clutter.planners.shelf import SearchParams
from bt_clutter.primitive import Plan, plan_primitive
from bt_clutter.primitives import DEPRECATED
from bt_clutter.primitives.spread import Spread, SpreadParams, SpreadPlan, SpreadPush
from bt_clutter.tasks.shelf import PlanShelfSearchParams
from bt_clutter.yamlsrc import SourceFileError


@dataclass(frozen=True)
class Inner:
    depth: float = param(0.1, doc="how deep", minimum=0.0, unit="m")
    hidden: int = 3  # a setting, not a parameter


@dataclass(frozen=True, kw_only=True)
class Outer:
    mode: Literal["a", "b"] = param("a", doc="the mode")
    width: float | None = param(None, doc="how wide", unit="m")
    count: int = param(REQUIRED, doc="how many")
    inner: Inner = group(Inner)


def test_params_of_reads_types_choices_ranges_and_units_from_the_fields():
    ps = params_of(Outer)
    assert list(ps) == ["mode", "width", "count", "depth"]  # groups flat, settings left out
    assert ps["mode"] == Param(str, "a", "the mode", choices=("a", "b"))
    assert ps["width"].check(None) is None and ps["width"].unit == "m"
    assert ps["count"].required
    assert ps["depth"].check(-1.0) == "must be at least 0, got -1.0"
    assert ps["depth"].range_text() == "[0, ] m"


def test_build_params_fills_defaults_and_nests_groups():
    built = build_params(Outer, {"count": 2, "depth": 1, "hidden": 5})
    assert built == Outer(count=2, inner=Inner(depth=1.0, hidden=5))
    assert isinstance(built.inner.depth, float)  # an integer from YAML becomes the float
    with pytest.raises(TypeError, match="no parameter nope"):
        build_params(Outer, {"count": 1, "nope": 1})


def test_a_name_declared_in_two_groups_is_an_error():
    @dataclass(frozen=True)
    class Twice:
        a: Inner = group(Inner)
        b: Inner = group(Inner)

    with pytest.raises(TypeError, match="declared twice"):
        params_of(Twice)


def test_each_primitive_declares_its_defaults_once():
    reg = registry.default_registry()
    for name, entry in reg.entries("primitive").items():
        if entry.alias_of:
            assert reg.get("primitive", entry.alias_of).target is entry.target
            continue
        params_type = getattr(entry.target, "params_type", None)
        assert params_type is not None, name
        assert entry.params == params_of(params_type), name
        defaults = params_type() if not any(p.required for p in entry.params.values()) else None
        for key, p in entry.params.items():  # the Param default is the dataclass default
            assert defaults is None or _flat(defaults)[key] == p.default, (name, key)


def _flat(instance: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in dataclasses.fields(instance):
        value = getattr(instance, f.name)
        out.update(_flat(value) if dataclasses.is_dataclass(value) else {f.name: value})
    return out


def test_the_shelf_search_node_and_the_planner_share_their_settings():
    node = registry.default_registry().get("node", "plan_shelf_search")
    assert node is not None and node.params == params_of(PlanShelfSearchParams)
    defaults = SearchParams()
    assert node.params["k_t"].default == defaults.sampling.k_t == 20_000
    assert node.params["k_v"].default == defaults.placement.k_v
    assert node.params["object_clearance"].default == defaults.placement.object_clearance
    built = build_params(PlanShelfSearchParams, {"k_t": 500, "tray": False})
    assert built.search == SearchParams.of(k_t=500) and built.tray is False
    assert built.search.updated(tray_slots=2).tray.tray_slots == 2


def test_the_framework_builds_the_params_a_primitive_plans_with():
    seen: list[Any] = []

    class Probe(Spread):
        def plan(self, belief: Any, target: Any, params: SpreadParams) -> Any:
            seen.append(params)
            return Plan("probe", target)

    plan_primitive(Probe(), None, None, {"push_distance": 1})
    assert seen == [SpreadParams(push_distance=1.0)]


def test_an_older_form_primitive_gets_its_defaults_as_keywords():
    class Old:
        params = {"speed": Param(float, 0.3), "name": Param(str, "x")}

        def plan(self, belief: Any, target: Any, **params: Any) -> Plan:
            return Plan("old", target, dict(params))

    assert plan_primitive(Old(), None, 1, {"name": "y"}).data == {"speed": 0.3, "name": "y"}


def test_typed_plans_list_their_fields_for_the_recording():
    push = SpreadPush(3, "x", 1, np.zeros(3), np.ones(3), 0.0)
    plan = SpreadPlan("tabletop.spread", None, region=2, pushes=[push], safe_z=0.1,
                      params=SpreadParams())
    assert list(plan.fields()) == ["region", "pushes", "safe_z", "params"]
    assert [list(q) for q in plan_points(plan.fields())] == [[0, 0, 0], [1, 1, 1]]
    assert Plan("x", None, {"extra": 1}).fields() == {"extra": 1}  # the older form


def test_deprecated_names_resolve_to_the_new_primitives():
    reg = registry.default_registry()
    for old, new in DEPRECATED.items():
        entry, target = reg.get("primitive", old), reg.get("primitive", new)
        assert entry is not None and target is not None, old
        assert entry.target is target.target and entry.alias_of == new
        assert entry.summary.startswith(f"deprecated alias of {new}")


def test_a_tree_naming_an_old_name_still_loads(write_tree):
    path = write_tree("""
        tree: t
        world: tabletop
        primitives: {spread: panda.spread}
        root: {primitive: {slot: spread, push_distance: 0.02}}
    """)
    assert load_tree(path).root is not None


def test_a_bad_value_is_reported_at_its_position(write_tree):
    path = write_tree("""
        tree: t
        world: clock
        primitives: {spread: tabletop.spread}
        root:
          sequence:
            - primitive: {slot: spread, push_distance: far}
            - plan_shelf_search: {k_t: 0}
    """)
    with pytest.raises(SourceFileError) as info:
        load_tree(path)
    found = [str(p) for p in info.value.problems]
    assert any(p.endswith(":6:48: primitive slot 'spread': parameter 'push_distance' expected "
                          'a number, got string "far"') for p in found), found
    assert any(":7:32:" in p and "'k_t' must be at least 1, got 0" in p for p in found), found


@pytest.mark.slow
def test_bt_clutter_nodes_lists_generated_params_with_ranges_and_units():
    out = subprocess.run([sys.executable, "-m", "bt_clutter", "nodes", "--kind", "primitive"],
                         capture_output=True, text=True, check=True).stdout
    assert "    push_distance: a number = 0.05 m  how far B is moved along each axis" in out
    assert ("panda.spread — deprecated alias of tabletop.spread (removed in the next release)"
            in out)
    nodes = subprocess.run([sys.executable, "-m", "bt_clutter", "nodes", "--kind", "node",
                            "--json"], capture_output=True, text=True, check=True).stdout
    search = next(r for r in json.loads(nodes) if r["name"] == "plan_shelf_search")
    assert search["params"]["k_t"] == {"type": "an integer", "required": False,
                                       "default": 20000, "minimum": 1, "range": "[1, ]",
                                       "doc": "target-pose samples"}
    assert search["params"]["object_clearance"]["unit"] == "m"


@pytest.mark.parametrize("value, says", [
    (float("nan"), "expected a finite number, got number nan"),  # NaN passes every bound
    (float("inf"), "expected a finite number, got number inf"),
    (10**400, "expected a finite number, got a 401-digit number"),
])
def test_a_number_parameter_refuses_what_is_no_setting(value, says):
    assert Param(float, 0.5, minimum=0.0, maximum=1.0).check(value) == says
    assert Param(float, 0.5).check(value) == says  # unbounded too
    assert Param(float, 0.5).check(2**63 - 1) is None
