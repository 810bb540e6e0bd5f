"""Task-specific node types (sorting, exploration), registered through :data:`PLUGIN`."""

PLUGIN = {
    "bt_clutter.tasks.sorting": {"node": ["table_clear", "region_is", "region_larger",
                                          "list_regions", "list_bricks", "check_progress",
                                          "list_pickable", "choose_perturbation",
                                          "clear_view"]},
    "bt_clutter.tasks.exploration": {"node": ["plan_exploration", "explored"]},
}
