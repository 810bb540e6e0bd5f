"""Interactive object search on a shelf (thesis 3.4.1 planning b-f, Algorithm 1), pure.

One planning step on a :class:`~bt_clutter.beliefs.shelf.ShelfBelief`:

1. **target-pose samples** (planning c): ``k_t`` poses of the target (upright, on the
   support, turned about the vertical), each a lattice of ~100 points of the
   target's known size, none of them in known-free space (beyond the thesis, with
   ``seen_free_stays_free``: nor in space seen free before a box was put there; the
   thesis' free state is the last resort of :func:`plan_step`);
2. **movable objects** (planning b): not partly hidden by another object's box,
   with a clear path for the hand's front grasp (fingers, hand housing and
   wrist footprints, :data:`~bt_clutter.domain.shelf.FRONT_HAND`);
3. **moves** (planning d): ``k_v`` destinations per object — anywhere free for an
   object the gripper can hold (``pick``), sideways into neighbouring free
   space for one too wide to grasp (``push``) — whose footprint, the path of the
   carried object and the hand's footprints collide with no other object nor
   the shelf's walls, within the hand's reach (``reach``: the robot's own
   :class:`~bt_clutter.geometry.shelf.FrontReach`, from its IK among the
   shelf's boards, for the grasp or push pose at the source and at the
   destination; without one, reach is not limited). Beyond the thesis:
   a destination may not hide, or stand in the hand's path to, another object
   that can be moved now (``keep_others_movable``: a one-step plan cannot see
   that it walls the search in), a place not even for an object hidden or
   blocked now (``keep_hidden_movable``: the free strip in front of a full front
   row is the second row's grasp path), and a place keeps
   ``object_clearance`` from other boxes (closer, perception merges the two); a push
   never strands its object against a side wall, where the hand no longer fits to push
   it back (``keep_pushes_reversible``; :func:`plan_step` keeps such pushes as the
   last resort); pushes take the level hand where it reaches, else the pitched one
   (the primitive's choice); and while the holding
   tray has free slots (``tray_slots``, 0 by default: the thesis' move set), a
   graspable object may also be taken off the shelf (``remove``): it reveals all
   its object hid and hides nothing, and is listed first, so of equal scores the
   planner removes rather than places (step 5: a remove may spend ``tray_slot_cost``, 0
   by default, and so does a place in front of space not seen free); with the tray full, an object on it
   (``tray_items``, the robot's record) may be put back onto a free shelf pose
   (``replace``, sampled like a pick): it reveals nothing, but frees the slot a
   remove needs as the second move of a plan;
4. **gain** (planning e): the fraction of the target samples a move sequence
   reveals, simulated on the belief: a sample is revealed when at least
   ``min_visible`` of its points are in the camera's line of sight once the
   moved objects' boxes stand at their destinations;
5. **search** (planning f): the sequence of at most ``horizon`` moves with the
   most score: its gain less ``tray_slot_cost`` (0 by default) of the samples per remove and per place
   with space not seen free straight behind it (it stands in the grasp path of what may
   stand there; the tray's few slots are kept for what has no place as good), never moving one object twice in a row (each object moves at most
   once per plan, at most ``tray_slots`` removes). In the tree (:func:`plan_step`), an adaptive plan revealing
   less than ``min_gain`` of the samples below the longest horizon raises the
   horizon instead, like a plan without gain in Algorithm 1; and a step that
   would end the search (no gain) plans once more without the preferences
   (``thesis_last_resort``, :func:`thesis_rules`): a place still never hides or blocks
   an object already seen or the seen target, nor comes within ``sight_margin`` of the
   lines of sight to their faces (:mod:`.keep_out`: a noisy camera loses a strip beside
   each edge), nor nearer another box than ``min_object_clearance``, and goes onto
   seen-free space only, where no target pose lies (``KEPT_BY_EVERY_RULE_SET``).
   Every move comes with the hand and tray slot the primitive will use, from the shared
   :func:`~bt_clutter.geometry.shelf_moves.move_path` (``Move.approach``,
   ``Move.tray_slot``): a move the primitive would refuse is never proposed.

Simulating moves is fast because lines of sight are computed once per voxel:
every sample point is taken at its voxel's centre, and each such voxel gets the
bit set of the object boxes between it and the camera (its *occluder mask*) and,
per candidate destination, whether the box placed there would hide it. Moving
the objects ``X`` reveals a point exactly when its mask is a subset of ``X`` and
no placed box hides it, so counting revealed points is sparse-matrix algebra.

The search is **exact** over the sampled moves. Horizon 1 evaluates every move.
Horizon 2 is a branch and bound: an upper bound per first move (its own gain plus
everything the second object could reveal if its destination hid nothing) orders
the first moves, each is expanded exactly over all second moves, and the search
stops when no remaining bound beats the best sequence found — so no sequence that
could be better is skipped. :func:`search_exhaustive` evaluates every sequence
one by one (the reference the tests compare with, and the path for horizons >= 3).

    problem = SearchProblem.build(belief, SearchParams.of(k_t=20_000, k_v=50), seed=0)
    plan = problem.best_plan(horizon=1)       # ShelfPlan: moves, gain, ...
    plan_step("adaptive", belief, horizon, params, rng)   # what the tree's node calls

The package: :mod:`.settings` (the settings, in groups; what a step returns),
:mod:`.samples` (planning c), :mod:`.moves` (planning b and d; :mod:`.keep_out`, what a
place keeps out of), :mod:`.problem`
(planning e and f, the exact searches), :mod:`.step` (the tree's step).
"""

from bt_clutter.planners.shelf.problem import SearchProblem, search_exhaustive
from bt_clutter.planners.shelf.samples import (
    footprint_overlap,
    sample_target_poses,
    target_lattice,
)
from bt_clutter.planners.shelf.settings import (
    NO_GAIN,
    NO_MOVES,
    NOT_HERE,
    PLANNERS,
    REMOVE,
    REPLACE,
    WALL,
    GainSettings,
    HandSettings,
    PlacementSettings,
    PushSettings,
    RefusalSettings,
    SamplingSettings,
    SearchParams,
    ShelfPlan,
    TrayItem,
    TraySettings,
)
from bt_clutter.planners.shelf.step import plan_step, random_plan, thesis_rules

__all__ = [
    "NO_GAIN", "NO_MOVES", "NOT_HERE", "PLANNERS", "REMOVE", "REPLACE", "WALL", "GainSettings",
    "HandSettings", "PlacementSettings", "PushSettings", "RefusalSettings", "SamplingSettings",
    "SearchParams", "SearchProblem", "ShelfPlan", "TrayItem", "TraySettings",
    "footprint_overlap", "plan_step", "random_plan", "sample_target_poses", "search_exhaustive",
    "target_lattice", "thesis_rules",
]
