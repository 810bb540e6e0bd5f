"""The sorting table's layout, known a priori to the robot (like a map of its workcell).

Frame: the table top lies in the XY plane at :data:`TABLE_TOP_Z`; X points away
from the robot (thesis Fig. 2.5); the robot base stands at the origin, at the
table's near edge. The simulator builds the table from these figures,
perception crops its cloud to the table volume, scene generators place bricks
in the scene area and the push primitives keep bricks inside the work area.
All lengths in metres.
"""

from __future__ import annotations

# Table: centre of its top surface and its half extents.
TABLE_CENTER_XY = (0.55, 0.0)
TABLE_HALF_EXTENTS = (0.30, 0.40)
TABLE_TOP_Z = 0.0
# The approximate box around the table top that perception cuts the cloud to (thesis
# 2.5.1's a-priori bounding box): the top's extent less 5 mm, from 5 cm below it to
# 25 cm above. Perception finds the table's height itself (the fitted plane).
_VOLUME_MARGIN = 0.005
TABLE_VOLUME_LO = (TABLE_CENTER_XY[0] - TABLE_HALF_EXTENTS[0] + _VOLUME_MARGIN,
                   TABLE_CENTER_XY[1] - TABLE_HALF_EXTENTS[1] + _VOLUME_MARGIN,
                   TABLE_TOP_Z - 0.05)
TABLE_VOLUME_HI = (TABLE_CENTER_XY[0] + TABLE_HALF_EXTENTS[0] - _VOLUME_MARGIN,
                   TABLE_CENTER_XY[1] + TABLE_HALF_EXTENTS[1] - _VOLUME_MARGIN,
                   TABLE_TOP_Z + 0.25)

# The robot base (the Panda's link 0) stands level with the table top, facing +X.
ROBOT_BASE_XYZ = (0.0, 0.0, 0.0)
# Horizontal distance from the robot base beyond which a brick on the table cannot
# be picked top-down: such a brick counts as lost (thesis 2.6). The Panda's reach is
# 855 mm to the wrist; with the hand pointing down and the fingertips at the table,
# IK solves to about 0.76 m, so 0.72 m keeps a margin.
REACH_RADIUS = 0.72

# Area where scenes place bricks: in easy reach of the Panda, in view of the camera.
SCENE_CENTER_XY = (0.50, 0.0)
SCENE_MAX_HALF_EXTENTS = (0.15, 0.20)

# Where pushes may move bricks: the scene area plus a 3 cm margin, still in top-down
# reach (spread and tumble turn a push around rather than leave it).
WORK_AREA_MARGIN = 0.03
WORK_AREA_MIN = (SCENE_CENTER_XY[0] - SCENE_MAX_HALF_EXTENTS[0] - WORK_AREA_MARGIN,
                 SCENE_CENTER_XY[1] - SCENE_MAX_HALF_EXTENTS[1] - WORK_AREA_MARGIN)
WORK_AREA_MAX = (SCENE_CENTER_XY[0] + SCENE_MAX_HALF_EXTENTS[0] + WORK_AREA_MARGIN,
                 SCENE_CENTER_XY[1] + SCENE_MAX_HALF_EXTENTS[1] + WORK_AREA_MARGIN)

# Pushes (spread, tumble) keep the bricks they drive within this distance of the
# robot base: inside REACH_RADIUS with room for a brick's length, so a brick
# pushed along with the target does not end beyond reach either.
PUSH_RADIUS = REACH_RADIUS - 0.05
# How far ahead of the fingers' end point a push may drive bricks: the pushed
# brick's own half length plus one more brick shoved ahead of it.
PUSH_FRONT_MARGIN = 0.05
