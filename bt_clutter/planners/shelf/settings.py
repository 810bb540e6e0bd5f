"""The shelf search's settings, in groups of related knobs, and what a step returns.

Each group is a frozen parameter dataclass (:mod:`bt_clutter.params`): a field made
with :func:`~bt_clutter.params.param` is also a parameter of the tree's
``plan_shelf_search`` node (its default and doc declared here, once); the other
fields are settings a tree does not set (a priori geometry, the robot's own records).
:class:`SearchParams` holds one of each group; :meth:`SearchParams.of` and
:meth:`SearchParams.updated` take the settings by their (unique) names, flat::

    params = SearchParams.of(k_t=2000, k_v=20, tray_slots=1)
    params.sampling.k_t, params.placement.k_v, params.tray.tray_slots   # 2000 20 1
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from bt_clutter.beliefs.shelf import Move
from bt_clutter.domain.shelf import (
    FRONT_HAND,
    PITCHED_HAND,
    SHELF,
    TARGET,
    TRAY,
    FrontHand,
    ShelfLayout,
    TrayLayout,
)
from bt_clutter.geometry.shelf import FrontReach
from bt_clutter.params import build_params, group, param

PLANNERS: tuple[str, ...] = ("adaptive", "greedy", "random")
NOT_HERE = "target not here"
NO_MOVES = "no valid moves"
NO_GAIN = "no information gain"
REMOVE = "remove"  # a move's kind: off the shelf to the holding tray
REPLACE = "replace"  # a move's kind: from the holding tray back onto a free shelf pose
# Blocker bit of the shelf's walls (object bits are 0..60): a move blocked by a wall is
# never valid, whatever is moved first.
WALL = np.int64(1) << np.int64(62)


@dataclass(frozen=True)
class TrayItem:
    """An object the robot put on the holding tray (its own record: the camera does not
    see the tray): the slot it stands on and its size (depth, width, height above the
    support)."""

    slot: int
    size: tuple[float, float, float]


@dataclass(frozen=True)
class SamplingSettings:
    """Target-pose samples (planning c)."""

    k_t: int = param(20_000, doc="target-pose samples", minimum=1)
    target_size: tuple[float, float, float] = TARGET.size
    target_points: tuple[int, int, int] = (4, 4, 6)  # lattice per sample: 96 points
    sample_batches: int = 30  # rejection-sampling rounds of 2 k_t candidates each
    # A target pose never overlaps space seen free, also where a box stands now: the
    # target does not move, so space it was seen not to fill stays without it (beyond the
    # thesis' free state, which counts a box's footprint as free only once it leaves).
    # Otherwise a box put into known-free space makes its own footprint look hidden, and
    # moving it away again looks like a reveal: pushed back and forth, it reveals nothing.
    seen_free_stays_free: bool = param(
        True, doc="no target pose where space was seen free, also under a box put there "
        "since (the thesis' free state only as the last resort; false: the thesis' free "
        "state)")


@dataclass(frozen=True)
class GainSettings:
    """What counts as revealed (planning e) and when a plan is worth it (planning f)."""

    min_visible: int = param(5, doc="points of a target sample in view to count it revealed",
                             minimum=1)
    # An adaptive plan revealing less than this fraction of the samples (slivers along the
    # edges of shadows) below the longest horizon raises the horizon instead.
    min_gain: float = param(0.10, doc="adaptive: below the longest horizon, a plan revealing "
                            "less than this fraction of the samples raises the horizon",
                            minimum=0.0, maximum=1.0)
    # Before a search gives up (no plan with any gain at the longest horizon, or nothing to
    # move), plan_step plans once more with relaxed rules for destinations: only the
    # preferences go (object_clearance down to min_object_clearance, pushes against a
    # side wall, places in a push-only object's push room). What the search has learned
    # stays: a place never hides or stands in the grasp path of an object already seen
    # (keep_others_movable, keep_hidden_movable), keeps sight_margin from the lines of
    # sight to their faces, and never comes nearer another box than perception can
    # separate (min_object_clearance): step.KEPT_BY_EVERY_RULE_SET. (Dropping those re-hid the target's occluder and
    # walled in its grasp path until the budget ran out.)
    thesis_last_resort: bool = param(
        True, doc="before the search gives up (no plan with gain), plan once more without "
        "the spacing preferences (never hiding or blocking a seen object; false: give up)")
    # A fetch follows the search (trees/fetch.yaml): a sample a move reveals counts 1 + this
    # when the hand's path to it is clear after the move, a hidden one - this when the moved
    # box now stands in its path (planners/shelf/fetch_objective.py).
    fetch_weight: float = param(
        0.0, doc="the search's planning, when a fetch follows: a revealed target sample "
        "counts 1 + this when the move also leaves the hand's grasp path to it clear, a "
        "still hidden one - this when the moved box now stands in its path (horizon 2: the "
        "places' cost only; 0: "
        "samples revealed only, the thesis' objective; fetch.yaml: 1)", minimum=0.0)


@dataclass(frozen=True)
class PlacementSettings:
    """Where a move may put an object (planning d)."""

    k_v: int = param(50, doc="destinations sampled per object", minimum=1)
    candidates_per_destination: int = 30
    clearance: float = 0.006  # kept between a destination and anything else, m
    # Kept between a place (pick) and another object's box (beyond the thesis): closer, the
    # two clusters merge in perception (cluster and fragment gaps 1.2-2 cm, 3 cm to
    # attach stragglers) and the planner sees one wide object it can only push. (A push
    # keeps ``clearance``: it slides an object along its row, where room is short.)
    object_clearance: float = param(0.03, doc="kept between a place and other boxes: "
                                    "closer, perception merges the two (the last resort keeps "
                                    "min_object_clearance)", minimum=0.0, unit="m")
    # The least clearance any rule set keeps between a place and another box, the last
    # resort included: perception attaches stragglers to a cluster within 3 cm, and a box
    # placed 2.3 cm in front of a same-coloured can merged with it into one push-only
    # blob (issue 23). 0.03 until the separation measurement of perception gives its own.
    min_object_clearance: float = param(0.03, doc="the least clearance between a place and "
                                        "other boxes under any rules, the last resort "
                                        "included", minimum=0.0, unit="m")
    min_displacement: float = 0.04  # shortest move worth making, m
    # A plan's later move keeps its path (the hand reaching for its object, the carried
    # object, the place) this far from where an earlier move puts its box, m: the box
    # lands within a few centimetres of plan (a push slid one 1.8 cm on) and is perceived
    # afresh before the next move, which the primitive checks against that new box (an
    # exact fit was refused).
    landing_margin: float = 0.025

    @property
    def place_clearance(self) -> float:
        """What a place keeps from other boxes: the preference, at least the minimum."""
        return max(self.object_clearance, self.min_object_clearance)
    # Never put an object where it hides, or blocks the hand's path to, another object
    # that can be moved now (a one-step plan cannot see that it walls a search in).
    keep_others_movable: bool = True
    # ... nor (picks) one that is hidden or blocked now: once uncovered it would be walled
    # in (beyond the thesis; the free strip in front of a full front row is every second-row
    # object's grasp path). False: only the objects movable now.
    keep_hidden_movable: bool = param(True, doc="a place never hides or blocks an object "
                                      "hidden or blocked now (false: only those movable now)")
    # A place hides an object's face already when within this of the lines of sight to its
    # edges (keep_out): the depth camera loses a strip beside every foreground edge (its
    # projector's shadow, edge dropout), and a neighbour seen narrower is re-planned as
    # another object. Kept by every rule set, the last resort included.
    sight_margin: float = param(0.015, doc="a place keeps this clear of the lines of sight to "
                                "another object's face edges (a noisy camera loses a strip "
                                "beside each edge; every rule set)", minimum=0.0, unit="m")
    # ... nor stands in, or hides the front of, the shortest push of an object too wide to
    # grasp (its push paths are its grasp paths). A preference: the last resort drops it
    # (in a crowded shelf it can leave no place at all).
    keep_push_room: bool = True
    # Objects (indices into this belief's objects) a place need not keep movable: the last
    # resort's second round sets it to those walled in (hidden, or the grasp path blocked)
    # by an object that has no move at all, where keeping them movable keeps nothing.
    unprotected: tuple[int, ...] = ()


@dataclass(frozen=True)
class PushSettings:
    """Sideways pushes of objects too wide to grasp (thesis 3.4.1)."""

    min_push: float = 0.04
    max_push: float = 0.15  # "neighbouring free space" of a push, m
    min_push_height: float = 0.13  # shorter objects cannot be pushed by the edge-on hand, m
    # Never push a push-only object where the turned hand no longer fits (or reaches) on its
    # far side, against a side wall: it could never be pushed back out of that column and
    # walls in what stands behind it, also what is not seen yet (beyond the thesis).
    # plan_step keeps such pushes as the last resort.
    keep_pushes_reversible: bool = param(True, doc="push an object where the hand cannot push "
                                         "it back (against a side wall) only as the last "
                                         "resort")


@dataclass(frozen=True)
class HandSettings:
    """The front hand, where it reaches, and the shelf it reaches into."""

    # Where the robot's front hand reaches (its IK among the shelf's boards, a priori):
    # moves whose grasp or push poses lie beyond are never proposed. None: no limit.
    reach: FrontReach | None = None
    layout: ShelfLayout = SHELF  # where the hand enters the shelf, its walls
    level: FrontHand = FRONT_HAND  # the level hand, used wherever it reaches
    pitched: FrontHand = PITCHED_HAND  # deeper, pitched down (needs ``reach``)
    # Widest perceived box the gripper is planned to close on (None: the hand's
    # ``max_grasp_width``, its opening less ``open_margin``). Boxes stand turned by up to
    # 0.15 rad, which widens a 6.5 cm juice box's bounding box to 7.2 cm.
    max_grasp_width: float | None = param(None, doc="widest perceived box planned as a pick "
                                          "(null: the hand's opening less its margin, 6.8 cm)",
                                          minimum=0.0, unit="m")
    face_margin: float = 0.01  # inset of the face points tested for partial occlusion


@dataclass(frozen=True)
class TraySettings:
    """The holding tray (beyond the thesis' pick / push), by the robot's own record."""

    # Free slots: a graspable movable object may also be taken off the shelf (``remove``),
    # revealing what it hid without walling anything in; at most this many removes per
    # plan. 0: the thesis' move set.
    tray_slots: int = 0
    # What stands on the tray. With the tray full, each may be put back onto a free shelf
    # pose (``replace``, placed like a pick): worth nothing alone, it frees the slot the
    # next move's remove needs (a plan of two moves). A replace hides what its box hides,
    # so the pair's gain counts the space it covers again.
    tray_items: tuple[TrayItem, ...] = ()
    tray_layout: TrayLayout = TRAY
    # While the tray holds anything, no place (pick, or a replace with another object left
    # there) whose hand comes this close (m) to the tray's footprint: placing by the
    # shelf's -Y front corner, the hand's 21 cm housing swept a tray object off (fetch
    # experiment, n6-d2-s0).
    tray_sweep_margin: float = 0.01
    # What a tray slot is worth, as a fraction of the target samples: a plan is scored by
    # what it reveals less this much per remove and per place with space not seen free
    # straight behind it (in the grasp path of what may stand there, seen or not), so a
    # remove is planned only where it reveals this much more than a place in front of no
    # hidden space (the gain reported is what the plan reveals). The tray's few slots are for what has no place as good: deep
    # occluders only the pitched hand reaches, where few places fit. Spent on front boxes
    # that had a place revealing as much (the first two moves of most crowded searches),
    # the box hiding the target could later go only to the full tray (n7-d2-s15,
    # n8-d2-s23). 0 (the default): of equal gains the remove (listed first), the thesis'
    # most gain otherwise. On 80 episodes of the sweep's settings 0.02 and 0 found as
    # many targets, within one or two, so the default keeps the previous rule.
    tray_slot_cost: float = param(0.0, doc="what a remove to the tray, or a place in front "
                                  "of space not seen free, costs a plan's score (fraction of "
                                  "the target samples): the tray is kept for what has no "
                                  "place as good (0: of equal gains the remove; 0.02 tried)",
                                  minimum=0.0, maximum=1.0)


@dataclass(frozen=True)
class RefusalSettings:
    """Moves the robot refused or failed this search (its own record: unreachable,
    collision, blocked), beyond the thesis: a move of the same object, of the same kind,
    to within ``refused_radius`` of one of them is not proposed again (the same IK would
    refuse it)."""

    refused: tuple[Move, ...] = ()
    refused_radius: float = 0.05
    # A refused move belongs to the object now standing where its source stood: boxes are
    # re-perceived every observation, so a refused object never stands exactly there. Its
    # centre within this of the source's, or, as wide as the source (within
    # ``refused_source_width``), its footprint covering at least ``refused_source_overlap``
    # of the smaller of the two footprints: a box given more depth once more of it is seen
    # moves its centre by centimetres, but not its width; a neighbour's box does not
    # overlap the source, and a box perception merged with a neighbour is wider. Of several
    # such objects, the one overlapping most.
    refused_source_radius: float = 0.04
    refused_source_overlap: float = 0.5
    refused_source_width: float = 0.02


@dataclass(frozen=True)
class SearchParams:
    """The planner's settings, by group (defaults: the thesis' k_t = 20,000, k_v = 50)."""

    sampling: SamplingSettings = group(SamplingSettings)
    gain: GainSettings = group(GainSettings)
    placement: PlacementSettings = group(PlacementSettings)
    push: PushSettings = group(PushSettings)
    hand: HandSettings = group(HandSettings)
    tray: TraySettings = group(TraySettings)
    refusals: RefusalSettings = group(RefusalSettings)

    def __post_init__(self) -> None:
        if self.sampling.k_t < 1 or self.placement.k_v < 1:
            raise ValueError("k_t and k_v must be at least 1")
        if self.gain.min_visible < 1:
            raise ValueError("min_visible must be at least 1")
        if self.tray.tray_slots < 0:
            raise ValueError("tray_slots must not be negative")

    @classmethod
    def of(cls, **settings: Any) -> SearchParams:
        """The defaults with ``settings`` (flat names, e.g. ``k_t=2000, reach=...``)."""
        return build_params(cls, settings)

    def updated(self, **settings: Any) -> SearchParams:
        """These settings with some changed, by their flat names."""
        groups: dict[str, Any] = {}
        for name in ("sampling", "gain", "placement", "push", "hand", "tray", "refusals"):
            current = getattr(self, name)
            mine = {k: v for k, v in settings.items() if hasattr(current, k)}
            groups[name] = replace(current, **mine) if mine else current
        unknown = set(settings) - {k for g in groups.values() for k in vars(g)}
        if unknown:
            raise TypeError(f"SearchParams has no setting {', '.join(sorted(unknown))}")
        return replace(self, **groups)


@dataclass(frozen=True)
class ShelfPlan:
    """A planned move sequence and what the planner knows about it."""

    moves: tuple[Move, ...]
    gain: float  # fraction of the target samples the sequence reveals
    revealed: int  # how many samples
    samples: int  # valid target samples (0: the target cannot be here)
    horizon: int
    exhausted: bool = False  # no plan with gain exists (stop: see reason)
    reason: str = ""
    seconds: float = 0.0  # wall-clock planning time (experiments only)
    evaluated: int = 0  # move sequences whose gain was computed exactly
    stats: dict[str, Any] = field(default_factory=dict)
