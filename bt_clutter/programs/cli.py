"""``bt-clutter``: run, validate, render and list trees; run experiments and benchmarks.

Invalid input (tree, scene or world files, bad options) prints
``FILE:LINE:COL: message`` lines and exits with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from bt_clutter.yamlsrc import SourceFileError

EXIT_OK, EXIT_FAILURE, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130

# Experiment and benchmark commands live in their own modules, each exposing
# add_arguments(parser) and main(args) -> int; imported lazily so a broken or
# slow-to-import one never affects `run` or `validate`.
EXPERIMENTS = {
    "sorting": ("bt_clutter.experiments.sorting", "Table 2.1 / Fig. 2.16: naive vs manipulation-aided sorting"),
    "exploration": ("bt_clutter.experiments.exploration", "Figs 3.4-3.7: adaptive-horizon exploration"),
    "perception": ("bt_clutter.experiments.perception", "perception accuracy vs ground truth"),
    "shelf": ("bt_clutter.experiments.shelf", "thesis 3.4: object search on a shelf, adaptive vs greedy vs random"),
    "contextual": ("bt_clutter.experiments.contextual", "Figs 4.6-4.7 / Table 4.1: contextual object search"),
    "report": ("bt_clutter.experiments.report", "redraw a sweep's tables and figures from DIR/results.jsonl"),
}
BENCHMARKS = {
    "executive": ("bt_clutter.benchmarks.executive", "tick cost of a loaded tree vs hand-built py_trees; load time"),
    "perception": ("bt_clutter.benchmarks.perception", "one perception update (render + cloud + plane + clusters)"),
    "sorting": ("bt_clutter.benchmarks.sorting", "real-time factor of an 18-brick sorting episode"),
    "planner": ("bt_clutter.benchmarks.planner", "exploration planner timings (Algorithm 1)"),
    "shelf": ("bt_clutter.benchmarks.shelf", "shelf search: perception + belief update, planning at H=1/H=2, real-time factor"),
    "contextual": ("bt_clutter.benchmarks.contextual", "loopy BP solve, contextual-SC decision, the 210x4 experiment"),
    "experiments": ("bt_clutter.benchmarks.experiments", "sweep throughput: 1 vs 2 local workers, Ray vs local"),
}


def _key_value(text: str) -> tuple[str, Any]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    key, _, value = text.partition("=")
    try:
        parsed = yaml.safe_load(value) if value else ""
    except yaml.YAMLError:
        parsed = value
    return key.strip(), parsed


def _slot_impl(text: str) -> tuple[str, str]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected SLOT=IMPLEMENTATION, got {text!r}")
    slot, _, impl = text.partition("=")
    return slot.strip(), impl.strip()


def _print_problems(exc: SourceFileError) -> int:
    for problem in exc.problems:
        print(problem, file=sys.stderr)
    count = len(exc.problems)
    print(f"{count} problem{'s' if count != 1 else ''} found", file=sys.stderr)
    return EXIT_INVALID


def cmd_run(args: argparse.Namespace) -> int:
    from bt_clutter.runner import RunError, run_tree

    # Ctrl-C must halt the tree even when started from a shell that ignores
    # SIGINT for background jobs: the runner turns it into a clean stop.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    scene = args.scene
    if scene is not None:
        from bt_clutter.shipped import scene_path

        try:
            scene = str(scene_path(scene))
        except FileNotFoundError as exc:
            print(f"{args.scene}:1:1: {exc}", file=sys.stderr)
            return EXIT_INVALID
    try:
        summary = run_tree(
            args.tree, scene=scene, seed=args.seed, params=dict(args.param or []),
            world_params=dict(args.world_param or []), primitives=dict(args.primitive or []),
            max_ticks=args.max_ticks, record=args.record, json_path=args.json, gui=args.gui,
            progress=not args.quiet,
        )
    except SourceFileError as exc:
        return _print_problems(exc)
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    print_summary(summary)
    if summary["status"] == "interrupted":
        return EXIT_INTERRUPTED
    return EXIT_OK if summary["status"] == "success" else EXIT_FAILURE


def print_summary(summary: dict[str, Any]) -> None:
    print(f"tree      {summary['tree']} ({summary['tree_file']}) on world {summary['world']}, "
          f"seed {summary['seed']}")
    status = summary["status"] + (f": {summary['reason']}" if summary["reason"] else "")
    print(f"status    {status}")
    print(f"ticks     {summary['ticks']}   sim time {summary['sim_time_s']:.2f} s   "
          f"wall time {summary['wall_time_s']:.2f} s   (x{summary['real_time_factor']} real time)")
    metrics = {k: v for k, v in summary["metrics"].items()
               if k not in ("sim_time_s", "wall_time_s")}
    if metrics:
        width = max(len(k) for k in metrics)
        print("metrics")
        for key, value in metrics.items():
            shown = f"{value:.3f}" if isinstance(value, float) else value
            print(f"  {key.ljust(width)}  {shown}")
    if summary.get("recording"):
        print(f"recording {summary['recording']}  (view with: rerun {summary['recording']})")


def cmd_trees(args: argparse.Namespace) -> int:
    from bt_clutter.shipped import shipped_trees, tree_summary, trees_dir

    trees = shipped_trees()
    width = max(len(name) for name in trees)
    for name, path in trees.items():
        print(f"{name.ljust(width)}  {tree_summary(path)}")
    print(f"\n{len(trees)} trees in {trees_dir()}; run one with `bt-clutter run NAME`")
    return EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    from bt_clutter.loader import load_tree

    status = EXIT_OK
    for path in args.files:
        try:
            loaded = load_tree(path, primitives=dict(args.primitive or []))
        except SourceFileError as exc:
            for problem in exc.problems:
                print(problem, file=sys.stderr)
            status = EXIT_INVALID
            continue
        print(f"{path}: ok ({loaded.node_count} nodes, tree {loaded.name!r})")
    return status


def cmd_render(args: argparse.Namespace) -> int:
    import py_trees

    from bt_clutter.loader import load_tree

    try:
        loaded = load_tree(args.tree)
    except SourceFileError as exc:
        return _print_problems(exc)
    if not args.output:
        print(py_trees.display.unicode_tree(loaded.root))
        return EXIT_OK
    out = Path(args.output)
    graph = py_trees.display.dot_tree(loaded.root)
    suffix = out.suffix.lower().lstrip(".")
    if suffix == "dot":
        out.write_text(graph.to_string())
    elif suffix in ("svg", "png", "pdf"):
        try:
            graph.write(str(out), format=suffix)
        except (FileNotFoundError, OSError) as exc:
            print(f"error: writing {suffix} needs graphviz's `dot` program "
                  f"(apt-get install graphviz): {exc}", file=sys.stderr)
            return EXIT_INVALID
    else:
        print(f"error: unknown output format {out.suffix!r}; use .dot, .svg, .png or .pdf",
              file=sys.stderr)
        return EXIT_INVALID
    print(f"wrote {out}")
    return EXIT_OK


def cmd_nodes(args: argparse.Namespace) -> int:
    from bt_clutter.registry import KINDS, default_registry

    registry = default_registry()
    kinds = [args.kind] if args.kind else list(KINDS)
    records: list[dict[str, Any]] = []
    for kind in kinds:
        for name, entry in sorted(registry.entries(kind).items()):
            records.append({
                "kind": kind, "name": name, "arity": entry.arity if kind == "node" else None,
                "plugin": entry.plugin, "summary": entry.summary,
                "params": {k: {"type": p.type_name(), "default": p.default_text(), "doc": p.doc}
                           for k, p in entry.params.items()},
                "reads": list(entry.reads), "writes": list(entry.writes),
            })
    if args.json:
        print(json.dumps(records, indent=2, default=str))
        return EXIT_OK
    for kind in kinds:
        print(f"== {kind}s ==")
        for rec in (r for r in records if r["kind"] == kind):
            shape = f" [{rec['arity']}]" if rec["arity"] and rec["arity"] != "leaf" else ""
            print(f"{rec['name']}{shape} — {rec['summary']}")
            for pname, p in rec["params"].items():
                doc = f"  {p['doc']}" if p["doc"] else ""
                print(f"    {pname}: {p['type']} = {p['default']}{doc}")
            if rec["reads"]:
                print(f"    reads: {', '.join(rec['reads'])}")
            if rec["writes"]:
                print(f"    writes: {', '.join(rec['writes'])}")
        print()
    for error in registry.errors:
        print(f"warning: {error}", file=sys.stderr)
    return EXIT_OK


def _mount(sub: argparse._SubParsersAction, table: dict[str, tuple[str, str]], group: str) -> None:
    for name, (module, help_text) in table.items():
        # Options go to the module's own parser (see cmd_module), so none here.
        parser = sub.add_parser(name, help=help_text, add_help=False)
        parser.set_defaults(module=module, prog=f"bt-clutter {group} {name}", about=help_text)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bt-clutter", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a tree file", description="Run a YAML tree on its world.")
    run.add_argument("tree", help="tree file (YAML) or shipped tree name (see `bt-clutter trees`)")
    run.add_argument("--scene", help="scene / grid file, or a shipped one's name, for the tree's "
                     "world (default: built-in)")
    run.add_argument("--seed", type=int, default=0, help="seed fixing the whole run (default 0)")
    run.add_argument("--record", metavar="PATH.rrd", help="write a rerun recording")
    run.add_argument("--max-ticks", type=int, default=None, help="stop after N ticks")
    run.add_argument("--json", metavar="PATH", help="write the run summary as JSON")
    run.add_argument("--primitive", action="append", type=_slot_impl, metavar="SLOT=IMPL",
                     help="rebind a primitive slot for this run (name or package.module:Class)")
    run.add_argument("--param", action="append", type=_key_value, metavar="KEY=VALUE",
                     help="override a tree parameter")
    run.add_argument("--world-param", action="append", type=_key_value, metavar="KEY=VALUE",
                     help="override a world parameter")
    run.add_argument("--gui", action="store_true", help="pybullet GUI (needs a display)")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.set_defaults(func=cmd_run)

    trees = sub.add_parser("trees", help="list the shipped trees")
    trees.set_defaults(func=cmd_trees)

    validate = sub.add_parser("validate", help="check tree files without running them")
    validate.add_argument("files", nargs="+")
    validate.add_argument("--primitive", action="append", type=_slot_impl, metavar="SLOT=IMPL")
    validate.set_defaults(func=cmd_validate)

    render = sub.add_parser("render", help="draw a tree (terminal, or .dot/.svg/.png)")
    render.add_argument("tree")
    render.add_argument("-o", "--output", help="output file: .dot, or .svg/.png (needs graphviz)")
    render.set_defaults(func=cmd_render)

    nodes = sub.add_parser("nodes", help="list node types, primitives, worlds and pipelines")
    nodes.add_argument("--kind", choices=("node", "primitive", "world", "perception"))
    nodes.add_argument("--json", action="store_true", help="machine-readable listing")
    nodes.set_defaults(func=cmd_nodes)

    experiment = sub.add_parser("experiment", help="reproduce the thesis' experiments")
    _mount(experiment.add_subparsers(dest="experiment", required=True), EXPERIMENTS, "experiment")
    experiment.set_defaults(func=cmd_module)

    bench = sub.add_parser("bench", help="benchmarks that print figures")
    _mount(bench.add_subparsers(dest="bench", required=True), BENCHMARKS, "bench")
    bench.set_defaults(func=cmd_module)
    return parser


def cmd_module(args: argparse.Namespace) -> int:
    """Import the experiment/benchmark module only now, and let it parse its own options."""
    from bt_clutter.registry import import_quietly

    try:
        module = import_quietly(args.module)
    except ModuleNotFoundError as exc:
        print(f"error: {args.prog} is not available ({exc})", file=sys.stderr)
        return EXIT_INVALID
    parser = argparse.ArgumentParser(prog=args.prog, description=args.about)
    module.add_arguments(parser)
    options = parser.parse_args(args.rest)
    try:
        return int(module.main(options) or 0)
    except SourceFileError as exc:
        return _print_problems(exc)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if getattr(args, "module", None):
        args.rest = rest
    elif rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
