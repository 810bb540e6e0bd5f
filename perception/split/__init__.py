"""Splitting merged same-coloured bricks with the known footprints (2x2, 2x4).

Colour clustering (:mod:`perception.bricks`) cannot separate touching bricks
of one colour: they come out as one over-long or L-shaped "brick", and a
brick half hidden under a same-coloured one vanishes into it. The footprints
are known a priori, so a cluster is explained by the *fewest oriented
rectangles* of those sizes that cover its top-view points at their heights::

    pieces = split_cluster(points, context)   # [] when one brick explains it
    [(p.size, p.center, p.yaw, len(p.members)) for p in pieces]

How (all on arrays, deterministic):

1. *Top faces.* A point is on a top face when no point (of the cluster or of
   its surroundings) within ``top_radius`` rises more than ``top_rise`` above
   it; side faces, seen edge-on by the head camera, lie under a top edge.
2. *Plateaus.* Top points linked within ``link`` in the plane and ``link_dz``
   in height form a plateau: the top faces of one or more bricks at one level
   (a tilted face stays one plateau), processed from the highest down.
3. *Cover.* Each plateau is covered greedily by rectangles of the known sizes
   in a few candidate orientations (the plateau's hull edges and principal
   axes, modulo 90°), every placement on a 1.5 mm raster scored at once with
   integral images: points newly explained, minus the area left *unseen*
   (no point at or above the plateau there), minus a little area (so a 2x2
   explains a 2x2 blob). A placement is invalid where it would hide what the
   camera saw: points lower than the plateau (the table, other bricks) inside
   it, nor another object's top face at the plateau's height (two objects cannot
   fill one place). Orientations come from the plateau, then from the points
   still unexplained and from each separate blob of them (the outline of several
   bricks together shows none of their edges). Rectangles of one plateau do not
   overlap; one may lie under a higher plateau's (a brick under a brick).
4. *Fewest footprints.* Two pieces of one level, placed by different cover groups,
   whose points one 2x4 holds clear of that evidence are one 2x4 (a half-hidden 2x4
   shows as separate parts); a 2x4's visible end that a neighbour's footprint took
   is given back when clearly fewer points then lie outside their footprints
   (:mod:`perception.fit` places the rectangles).
5. *Members.* Every cluster point goes to the piece whose footprint (grown by
   a tolerance) holds it at a height it can have, else to the nearest piece.

A cluster one rectangle explains gives one piece; the caller may keep its
own measurement of such a brick.
"""

from bt_clutter.perception.split.cluster import split_cluster
from bt_clutter.perception.split.region import Segmentation, segment_region
from bt_clutter.perception.split.shapes import SHAPES, Piece, SplitParams
from bt_clutter.perception.split.surfaces import top_face_mask

__all__ = ["SHAPES", "Piece", "Segmentation", "SplitParams", "segment_region", "split_cluster",
           "top_face_mask"]
