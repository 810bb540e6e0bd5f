#!/usr/bin/env python3
"""Mutation check of the tests (issue 25): apply each hand-made bug alone, run the tests
that should catch it, restore the file, and print how many were caught.

    .venv/bin/python scripts/mutants.py            # all mutants (about 5 minutes)
    .venv/bin/python scripts/mutants.py ID ...     # some of them

The mutants are realistic bugs in the modules that carry the correctness claims
(loopy BP and its fallbacks, P_Y and H(Y), the gains of eq. 4.5-4.7, the contextual
and exploration planners, region states, the sorting metrics). Each runs in place on
this work tree, which must be clean (``git status``), and is undone in a ``finally``
and on SIGINT / SIGTERM. A mutant that survives is a test to write.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CO = "tests/cooccurrence tests/planners/test_contextual_gains.py tests/beliefs"
PL = "tests/planners tests/trees/test_contextual_tree.py tests/beliefs"
EX = "tests/bt_clutter/test_planner.py tests/bt_clutter/test_exploration.py tests/bt_clutter/test_without_simulators.py"
PE = "tests/perception"
MUTANTS = [
 ("lbp-no-damping", "bt_clutter/cooccurrence/lbp.py", "        if s.damping:\n", "        if False:\n", CO),
 ("lbp-no-cavity", "bt_clutter/cooccurrence/lbp.py", "cavity = belief[:, None, :] - msg.transpose(1, 0, 2)", "cavity = belief[:, None, :] - 0 * msg.transpose(1, 0, 2)", CO),
 ("lbp-final-no-evidence", "bt_clutter/cooccurrence/lbp.py", "    belief = log_u + msg.sum(axis=0)\n    belief -= belief.max(axis=1, keepdims=True)\n    p = np.exp(belief)", "    belief = msg.sum(axis=0)\n    belief -= belief.max(axis=1, keepdims=True)\n    p = np.exp(belief)", CO),
 ("lbp-converged-always", "bt_clutter/cooccurrence/lbp.py", "        if delta < s.tol:\n", "        if delta < s.tol or it > 5:\n", CO),
 ("lbp-damping-swapped", "bt_clutter/cooccurrence/lbp.py", "new = (1.0 - s.damping) * new + s.damping * msg", "new = s.damping * new + (1.0 - s.damping) * msg", CO),
 ("solver-no-retry", "bt_clutter/cooccurrence/solver.py", "        for damping in f.dampings:\n", "        for damping in ():\n", CO),
 ("solver-nonconverged-used", "bt_clutter/cooccurrence/solver.py", "        if r.converged:\n            return Solve(r.marginals, \"lbp\", tuple(attempts))", "        if True:\n            return Solve(r.marginals, \"lbp\", tuple(attempts))", CO),
 ("solver-gibbs-seed-order", "bt_clutter/cooccurrence/solver.py", "evidence_seed(key, f.seed)", "np.random.default_rng()", CO),
 ("target-seen-cells", "bt_clutter/cooccurrence/target.py", "q = np.where(unseen, marginals[:, target_state], 0.0)", "q = marginals[:, target_state].copy()", CO),
 ("target-state-off-by-one", "bt_clutter/cooccurrence/target.py", "q = np.where(unseen, marginals[:, target_state], 0.0)", "q = np.where(unseen, marginals[:, target_state - 1], 0.0)", CO),
 ("entropy-log2", "bt_clutter/cooccurrence/target.py", "return float(-(nz * np.log(nz)).sum())", "return float(-(nz * np.log2(nz)).sum())", CO),
 ("belief-updated-old-evidence", "bt_clutter/beliefs/contextual.py", "inf = self.solver.infer(state.evidence(), state.unseen(), state.target_category)", "inf = self.solver.infer(self.state.evidence(), state.unseen(), state.target_category)", PL),
 ("gain-unconditioned-chain", "bt_clutter/planners/contextual.py", "            if k:\n                inf = self._infer(evidence, unseen)\n", "            if False:\n                inf = self._infer(evidence, unseen)\n", PL),
 ("gain-reach-not-updated", "bt_clutter/planners/contextual.py", "            reach *= p_free\n", "            reach *= 1.0\n", PL),
 ("gain-categorize-states-off", "bt_clutter/planners/contextual.py", "p = self.belief.inference.marginals[w, 1:].astype(float)", "p = self.belief.inference.marginals[w, :-1].astype(float)", PL),
 ("gain-categorize-current-cell", "bt_clutter/planners/contextual.py", "        w = obj.origin\n", "        w = cell\n", PL),
 ("threshold-ge", "bt_clutter/planners/contextual.py", "if p_y.size and float(p_y.max()) > threshold:", "if p_y.size and float(p_y.max()) >= threshold:", PL),
 ("move-out-front-first", "bt_clutter/planners/contextual.py", "key=lambda d: (destination_cost(state, d, p_y), -d // state.cols, d)", "key=lambda d: (destination_cost(state, d, p_y), d // state.cols, d)", PL),
 ("categorize-limit-ignores-param", "bt_clutter/planners/contextual.py", "return max_categorized if max_categorized > 0 else CATEGORIZE_LIMIT.get(planner, 0)", "return CATEGORIZE_LIMIT.get(planner, 0)", PL),
 ("gain-tie-longer-plan", "bt_clutter/planners/contextual.py", "best = max(positive, key=lambda c: (c[1], -len(c[0])))", "best = max(positive, key=lambda c: (c[1], len(c[0])))", PL),
 ("reveal-order-no-stop", "bt_clutter/beliefs/search_state.py", "            if s == CellStatus.OCCUPIED:\n                break\n            if s == CellStatus.UNKNOWN:", "            if s == CellStatus.OCCUPIED:\n                continue\n            if s == CellStatus.UNKNOWN:", PL),
 ("visible-free-no-break", "bt_clutter/beliefs/search_state.py", "                if self.status[i] != CellStatus.FREE:\n                    break\n                out.append(i)", "                if self.status[i] != CellStatus.FREE:\n                    continue\n                out.append(i)", PL),
 ("refusal-memory-off", "bt_clutter/beliefs/search_state.py", "return not self.refused or self.move_key(kind, cells) not in self.refused", "return True", PL),
 ("pile-at-threshold", "perception/states.py", "if max_height > (max(pile_height, SINGLE_BRICK_HEIGHT) if single else pile_height):", "if max_height >= (max(pile_height, SINGLE_BRICK_HEIGHT) if single else pile_height):", PE),
 ("pile-single-margin", "perception/states.py", "if max_height > (max(pile_height, SINGLE_BRICK_HEIGHT) if single else pile_height):", "if max_height > pile_height:", PE),
 ("cluttered-two-neighbours", "perception/states.py", "if any(n > 0 for n in neighbours):", "if any(n > 1 for n in neighbours):", PE),
 ("oversize-ignored", "perception/states.py", "    if any(is_oversize(float(f[0]), float(f[1]), size_tolerance) for f in footprints):\n        return RegionState.CLUTTERED\n", "", PE),
 ("failures-without-lost", "sim/tabletop.py", "\"failures\": self._counts[\"empty_grasps\"] + self._counts[\"double_grasps\"] + lost,", "\"failures\": self._counts[\"empty_grasps\"] + self._counts[\"double_grasps\"],", "tests/sim/test_tabletop.py"),
 ("explore-reveal-through-objects", "bt_clutter/planners/exploration.py", "        for b in self.colbits[c][r + 1:]:\n            if objs & b:\n                break\n", "        for b in self.colbits[c][r + 1:]:\n            if objs & b:\n                continue\n", EX),
 ("explore-adaptive-no-raise", "bt_clutter/planners/exploration.py", "        if r.gain > 0 or r.exhausted:\n", "        if True:\n", EX),
 ("explore-tie-longer", "bt_clutter/planners/exploration.py", "if total > best[0] or (total == best[0] and length < best[1]):", "if total > best[0] or (total == best[0] and length > best[1]):", EX),
 ("explore-same-column-counts", "bt_clutter/planners/exploration.py", "g, nrev = (0, rev) if dc == c else (g0, rev0)", "g, nrev = (g0, rev0)", EX),
]


def main(only: set[str]) -> int:
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    if dirty:
        print("mutants: the work tree has changes; commit or stash them first", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # run the finally below
    results: list[tuple[str, str]] = []
    for mid, rel, old, new, tests in MUTANTS:
        if only and mid not in only:
            continue
        path = ROOT / rel
        text = path.read_text()
        if text.count(old) != 1:
            print(f"{mid}: the code it mutates changed ({rel}); update the mutant", flush=True)
            results.append((mid, "stale"))
            continue
        t0 = time.time()
        try:
            path.write_text(text.replace(old, new))
            r = subprocess.run(f"OPENBLAS_NUM_THREADS=1 timeout 600 {sys.executable} -m pytest -x -q "
                               f"-p no:cacheprovider -m 'not slow' {tests}", shell=True, cwd=ROOT,
                               capture_output=True, text=True)
        finally:
            path.write_text(text)
        status = {0: "SURVIVED", 1: "caught"}.get(r.returncode, f"error (exit {r.returncode})")
        print(f"{mid:34s} {status:10s} {time.time() - t0:4.0f} s  {rel}", flush=True)
        results.append((mid, status))
    caught = sum(s == "caught" for _, s in results)
    print(f"caught {caught} of {len(results)} mutants")
    return 0 if caught == len(results) else 1


if __name__ == "__main__":
    sys.exit(main(set(sys.argv[1:])))
