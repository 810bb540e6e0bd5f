"""Constants and a-priori facts: what the robot knows before it senses anything.

* :mod:`~bt_clutter.domain.duplo` — the brick palette, Duplo dimensions, :class:`BrickSpec`;
* :mod:`~bt_clutter.domain.tabletop` — the sorting table's layout;
* :mod:`~bt_clutter.domain.shelf` — the shelf, the target's size and colour, the tray, the hands;
* :mod:`~bt_clutter.domain.front_cells` — how the shelf is divided into cells (chapter 4 on a shelf);
* :mod:`~bt_clutter.domain.gripper` — the gripper's geometry;
* :mod:`~bt_clutter.domain.category_looks` — what each category looks like on the shelf;
* :mod:`~bt_clutter.domain.vectors` — type aliases for positions and joint vectors.

No algorithm lives here: beliefs are in :mod:`bt_clutter.beliefs`, pure geometry
in :mod:`bt_clutter.geometry`. Nothing here imports pybullet, open3d or any
other layer of the project (an import-linter contract holds it).
"""
