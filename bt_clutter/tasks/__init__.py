"""Task-specific node types (sorting, finding a brick, exploration, shelf search and fetch), registered through :data:`PLUGIN`."""

PLUGIN = {
    "bt_clutter.tasks.sorting": {"node": ["table_clear", "region_is", "region_larger",
                                          "list_regions", "list_bricks", "check_progress",
                                          "list_pickable", "choose_perturbation"]},
    "bt_clutter.tasks.finding": {"node": ["find_described", "choose_hiding_perturbation",
                                          "described_binned"]},
    "bt_clutter.tasks.exploration": {"node": ["plan_exploration", "explored"]},
    "bt_clutter.tasks.shelf": {"node": ["plan_shelf_search", "target_found", "move_is",
                                        "move_landed"]},
    "bt_clutter.tasks.fetch": {"node": ["plan_target_clearance", "target_fetched"]},
    "bt_clutter.tasks.contextual": {"node": ["plan_search", "target_visible", "learn_categories"]},
}
