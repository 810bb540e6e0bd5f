"""Manipulation primitives: one module each, grid and pybullet implementations.

Importing this package is cheap: :data:`PLUGIN` tells the registry which module
registers which primitive; a module is imported when a tree binds it to a slot.

Names say the world and task a primitive belongs to (``tabletop.*``: sorting on
the table; ``shelf_search.*``: object search on the shelf; ``shelf_contextual.*``:
the contextual search on the shelf; ``contextual_grid.*``, ``grid.relocate``,
``categorize.*``: the grid worlds). :data:`DEPRECATED` maps the old names, kept
as aliases for one release, to the new ones.
"""

# Old name -> new name: deprecated aliases, removed in the next release.
DEPRECATED = {
    "panda.pick_drop": "tabletop.pick_drop",
    "panda.spread": "tabletop.spread",
    "panda.tumble": "tabletop.tumble",
    "panda.relocate": "shelf_search.relocate",
    "panda.push": "shelf_search.push",
    "panda.remove": "shelf_search.remove",
    "panda.replace": "shelf_search.replace",
    "shelf.relocate": "shelf_contextual.relocate",
    "shelf.remove": "shelf_contextual.remove",
    "shelf.replace": "shelf_contextual.replace",
    "shelf.categorize": "shelf_contextual.categorize",
    "grid.remove": "contextual_grid.remove",
    "grid.replace": "contextual_grid.replace",
}

_MODULES = {
    "bt_clutter.primitives.pick_drop": ["tabletop.pick_drop"],
    "bt_clutter.primitives.spread": ["tabletop.spread"],
    "bt_clutter.primitives.tumble": ["tabletop.tumble"],
    "bt_clutter.primitives.clear_view": ["tabletop.clear_view"],
    "bt_clutter.primitives.grid_relocate": ["grid.relocate"],
    "bt_clutter.primitives.relocate": ["shelf_search.relocate"],
    "bt_clutter.primitives.push": ["shelf_search.push"],
    "bt_clutter.primitives.remove": ["shelf_search.remove"],
    "bt_clutter.primitives.replace": ["shelf_search.replace"],
    "bt_clutter.primitives.grid_hand": ["contextual_grid.remove", "contextual_grid.replace"],
    "bt_clutter.primitives.categorize": ["categorize.oracle", "categorize.cloud"],
    "bt_clutter.primitives.contextual_shelf": [
        "shelf_contextual.relocate", "shelf_contextual.remove", "shelf_contextual.replace",
        "shelf_contextual.push"],
    "bt_clutter.primitives.shelf_categorize": ["shelf_contextual.categorize"],
}

PLUGIN = {
    module: {"primitive": names + [old for old, new in DEPRECATED.items() if new in names]}
    for module, names in _MODULES.items()
}
