"""bt-clutter: run, validate, render and list behaviour trees; run experiments and benchmarks.

Invalid input (tree, scene or world files, bad options) prints
``FILE:LINE:COL: message`` lines and exits with status 2, never a traceback.
Exit status: 0 success, 1 the tree failed (or ran out of ticks), 2 invalid
input, 3 an error outside any node (a bug in the executive) or an output that
could not be written (a full disk: the recording, the --json summary, an
experiment's results), 130 interrupted (Ctrl-C), 143 terminated (SIGTERM).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from bt_clutter.watchdog import abandoned, exit_now
from bt_clutter.yamlsrc import SourceFileError

EXIT_OK, EXIT_FAILURE, EXIT_INVALID, EXIT_ERROR = 0, 1, 2, 3
EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143
RENDER_FORMATS = ("dot", "svg", "png", "pdf")

# Experiment and benchmark commands live in their own modules, each exposing
# add_arguments(parser) and main(args) -> int; imported lazily so a broken or
# slow-to-import one never affects `run` or `validate`.
EXPERIMENTS = {
    "sorting": ("bt_clutter.experiments.sorting", "Table 2.1 / Fig. 2.16: naive vs manipulation-aided sorting"),
    "exploration": ("bt_clutter.experiments.exploration", "Figs 3.4-3.7: adaptive-horizon exploration"),
    "perception": ("bt_clutter.experiments.perception", "perception accuracy vs ground truth"),
    "shelf": ("bt_clutter.experiments.shelf", "thesis 3.4: object search on a shelf, adaptive vs greedy vs random"),
    "contextual": ("bt_clutter.experiments.contextual", "Figs 4.6-4.7 / Table 4.1: contextual object search"),
    "find-brick": ("bt_clutter.experiments.find_brick", "find one described brick in a pile vs sorting everything"),
    "shelf-categorizer": ("bt_clutter.experiments.shelf_categorizer", "confusion matrix of the shelf's perceptual categorizer"),
    "report": ("bt_clutter.experiments.report", "redraw a sweep's tables and figures from DIR/results.jsonl"),
}
BENCHMARKS = {
    "executive": ("bt_clutter.benchmarks.executive", "tick cost of a loaded tree vs hand-built py_trees; load time"),
    "perception": ("bt_clutter.benchmarks.perception", "one perception update (render + cloud + plane + clusters)"),
    "sorting": ("bt_clutter.benchmarks.sorting", "real-time factor and stage costs of sorting episodes as the scene grows"),
    "planner": ("bt_clutter.benchmarks.planner", "exploration planner timings (Algorithm 1)"),
    "shelf": ("bt_clutter.benchmarks.shelf", "shelf search: perception + belief update, planning at H=1/H=2, real-time factor"),
    "separation": ("bt_clutter.benchmarks.separation", "shelf perception: same-coloured pairs separated per clearance (0.5-3 cm)"),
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


def _pin(text: str) -> tuple[str, int | str]:
    from bt_clutter.seeds import PinError, parse_pins

    try:
        ((name, value),) = parse_pins([text]).items()
    except PinError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return name, value


def _slot_impl(text: str) -> tuple[str, str]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected SLOT=IMPLEMENTATION, got {text!r}")
    slot, _, impl = text.partition("=")
    return slot.strip(), impl.strip()


def _count(minimum: int, what: str) -> Any:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected {what}, got {value}")
        return value

    return parse


def plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def _print_problems(exc: SourceFileError) -> int:
    for problem in exc.problems:
        print(problem, file=sys.stderr)
    print(f"{plural(len(exc.problems), 'problem')} found", file=sys.stderr)
    return EXIT_INVALID


def _terminate(signum: int, frame: Any) -> None:
    from bt_clutter.runner import Interrupted

    raise Interrupted(f"terminated by {signal.Signals(signum).name}")


def cmd_run(args: argparse.Namespace) -> int:
    from bt_clutter.runner import RunError, run_tree

    # Ctrl-C must halt the tree even when started from a shell that ignores SIGINT
    # for background jobs, and SIGTERM (a timeout, a CI cancel, docker stop) stops
    # the run the same way: the tree is halted, the summary and recording written.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _terminate)
    if args.gui and not os.environ.get("DISPLAY"):
        print("warning: --gui needs a display (DISPLAY is not set); running headless",
              file=sys.stderr)
    live = _live_sinks(args)
    if isinstance(live, int):
        return live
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
            world_type=args.world,
            max_ticks=args.max_ticks, record=args.record, json_path=args.json, gui=args.gui,
            progress=not args.quiet, pins=dict(args.pin or []), live=live,
        )
    except SourceFileError as exc:
        return _print_problems(exc)
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    print_summary(summary)
    if live is not None and live.serve_web is not None:
        _keep_serving(live)
    if summary["status"] == "interrupted":
        return EXIT_TERMINATED if "SIGTERM" in summary["reason"] else EXIT_INTERRUPTED
    if summary["status"] == "error":  # a bug outside any node, or an output not written
        print(f"error: {summary['reason']}", file=sys.stderr)
        return EXIT_ERROR
    return EXIT_OK if summary["status"] == "success" else EXIT_FAILURE


def _live_sinks(args: argparse.Namespace) -> Any:
    """The live viewers ``run`` streams to (a :class:`~bt_clutter.recording.Sinks`), None
    for none, or an exit status after an error message."""
    from bt_clutter.recording import Sinks, connect_url

    if not (args.view or args.serve_web is not None or args.connect):
        return None
    executable = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if args.view:
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            print("error: --view spawns the native rerun viewer, which needs a display "
                  "(neither DISPLAY nor WAYLAND_DISPLAY is set); on a headless machine use "
                  "--serve-web and open its URL from another one, or --record", file=sys.stderr)
            return EXIT_INVALID
        if not Path(executable).exists():
            print("error: --view needs the 'rerun' executable (from rerun-sdk) on PATH",
                  file=sys.stderr)
            return EXIT_INVALID
    sinks = Sinks(view=args.view, serve_web=args.serve_web, grpc_port=args.grpc_port,
                  connect=connect_url(args.connect) if args.connect else None, bind=args.bind,
                  executable=executable)
    if sinks.serve_web is not None:
        print(f"serving the run: open {sinks.web_url()} in a browser (gRPC at "
              f"{sinks.grpc_url()})", file=sys.stderr)
    return sinks


def _keep_serving(live: Any) -> None:
    """After a served run: keep the viewer's data until Ctrl-C when someone is at the
    terminal (a viewer that connects late still gets the whole run)."""
    if not sys.stdin.isatty():
        return
    print(f"the run is over; still serving at {live.web_url()} -- Ctrl-C to stop",
          file=sys.stderr)
    with contextlib.suppress(KeyboardInterrupt):
        signal.pause()


def _shown(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3f}".rstrip("0").rstrip(".") if value == value else "nan"
    return str(value)


def print_summary(summary: dict[str, Any], file: Any = None) -> None:
    """The run summary as tables (rich): what ran, how it ended, the metrics and the
    primitives' executions, successes and failure reasons."""
    from rich import box
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    out = file or sys.stdout
    console = Console(file=out, highlight=False, soft_wrap=True,
                      width=None if out.isatty() else 120)
    status = summary["status"]
    style = {"success": "green", "failure": "red", "error": "red", "interrupted": "yellow",
             "max_ticks": "yellow"}.get(status, "")
    head = Table(box=None, show_header=False, pad_edge=False)
    head.add_column(style="bold")
    head.add_column()
    where = summary["world"] or "-"
    if summary.get("scene"):
        where += f" (scene {summary['scene']})"
    head.add_row("tree", f"{summary['tree']} ({summary['tree_file']})")
    pins = ", ".join(f"{k}={v}" for k, v in (summary.get("pins") or {}).items())
    head.add_row("world", f"{where}, seed {summary['seed']}" + (f" (pinned {pins})" if pins else ""))
    if summary.get("bindings"):
        head.add_row("bindings", ", ".join(f"{k}={v}" for k, v in summary["bindings"].items()))
    head.add_row("status", f"[{style}]{status}[/{style}]" + (f": {summary['reason']}"
                                                           if summary["reason"] else ""))
    head.add_row("ticks", f"{summary['ticks']}   sim time {summary['sim_time_s']:.2f} s   "
                          f"wall time {summary['wall_time_s']:.2f} s   "
                          f"(x{summary['real_time_factor']} real time)")
    head.add_row("events", f"{summary['events']} logged, {plural(summary.get('errors', 0), 'error')}")
    for message in summary.get("error_messages") or ():
        head.add_row(Text("error", style="red"), Text(message))  # Text: no markup in messages
    console.print(head)
    metrics = {k: v for k, v in summary["metrics"].items() if k not in ("sim_time_s", "wall_time_s")}
    if metrics:
        table = Table(title="metrics", box=box.SIMPLE, title_justify="left", show_header=False)
        table.add_column(style="bold")
        table.add_column(justify="right")
        for key, value in metrics.items():
            table.add_row(key, _shown(value))
        console.print(table)
    if summary.get("primitives"):
        table = Table(title="primitives", box=box.SIMPLE, title_justify="left")
        for column in ("slot", "implementation", "executions", "successes", "failures"):
            table.add_column(column, justify="right" if column in ("executions", "successes")
                             else "left")
        for slot, stats in summary["primitives"].items():
            failures = dict(stats.get("failures", {}))
            if stats.get("plan_failures"):
                failures["(in planning)"] = stats["plan_failures"]
            table.add_row(slot, str(stats.get("implementation", "")), str(stats["executions"]),
                          str(stats["successes"]),
                          ", ".join(f"{k} {v}" for k, v in failures.items()) or "-")
        console.print(table)
    if summary.get("recording"):
        console.print(f"recording {summary['recording']}  (view with: rerun {summary['recording']})")


def cmd_trees(args: argparse.Namespace) -> int:
    from bt_clutter.shipped import shipped_trees, tree_summary, trees_dir

    trees = shipped_trees()
    width = max(len(name) for name in trees)
    for name, path in trees.items():
        print(f"{name.ljust(width)}  {tree_summary(path)}")
    print(f"\n{plural(len(trees), 'tree')} in {trees_dir()}; run one with 'bt-clutter run NAME'")
    return EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    from bt_clutter.programs.validate import validate_file

    status, problems = EXIT_OK, 0
    for name in args.files:
        try:
            what = validate_file(name, args.kind, primitives=dict(args.primitive or []),
                                 world=args.world, world_params=dict(args.world_param or []))
        except SourceFileError as exc:
            for problem in exc.problems:
                print(problem, file=sys.stderr)
            problems += len(exc.problems)
            status = EXIT_INVALID
            continue
        except FileNotFoundError as exc:
            print(f"{name}:1:1: {exc}", file=sys.stderr)
            problems += 1
            status = EXIT_INVALID
            continue
        print(f"{name}: ok ({what})")
    if problems:
        print(f"{plural(problems, 'problem')} found", file=sys.stderr)
    return status


def cmd_render(args: argparse.Namespace) -> int:
    from bt_clutter.dot import tree_dot
    from bt_clutter.loader import load_tree
    from bt_clutter.snapshot import render_tree, substitute_text, value_text

    out = Path(args.output) if args.output else None
    suffix = out.suffix.lower().lstrip(".") if out else ""
    if out is not None and suffix not in RENDER_FORMATS:
        print(f"error: unknown output format {out.suffix or '(none)'!r}; use "
              + ", ".join(f".{f}" for f in RENDER_FORMATS), file=sys.stderr)
        return EXIT_INVALID
    if out is not None:
        from bt_clutter.runner import RunError, check_output

        try:
            check_output(out, "-o")
        except RunError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_INVALID
    try:
        loaded = load_tree(args.tree, params=dict(args.param or []))
    except SourceFileError as exc:
        return _print_problems(exc)
    types = {key: info.type for key, info in loaded.info.items()}
    params = {key: info.params for key, info in loaded.info.items()}
    doc = substitute_text(loaded.doc, loaded.params)
    if out is None:
        print(f"{loaded.name} ({loaded.path})")
        if doc:
            print("\n".join("  " + line for line in doc.strip().splitlines()))
        if loaded.params:
            print("  params: " + ", ".join(f"{k}={value_text(v)}"
                                           for k, v in loaded.params.items()))
        print()
        print(render_tree(loaded.root, types, show_status=False, params=params))
        return EXIT_OK
    text = tree_dot(loaded.root, loaded.name, doc, types, params)
    if suffix == "dot":
        out.write_text(text)
    else:
        import pydot

        graphs = pydot.graph_from_dot_data(text)
        try:
            assert graphs
            graphs[0].write(str(out), format=suffix)
        except (FileNotFoundError, OSError) as exc:
            print(f"error: writing .{suffix} needs graphviz's 'dot' program "
                  f"(apt-get install graphviz): {exc}", file=sys.stderr)
            return EXIT_INVALID
    print(f"wrote {out}")
    return EXIT_OK


def node_records(kinds: Sequence[str]) -> list[dict[str, Any]]:
    """Every registered entry of ``kinds`` as plain JSON data."""
    from bt_clutter.params import json_value
    from bt_clutter.primitive import accepted_targets
    from bt_clutter.registry import default_registry

    registry = default_registry()
    records: list[dict[str, Any]] = []
    for kind in kinds:
        for name, entry in sorted(registry.entries(kind).items()):
            params = {}
            for key, p in entry.params.items():
                spec: dict[str, Any] = {"type": p.type_name(), "required": p.required}
                if not p.required:
                    spec["default"] = json_value(p.default)
                if p.choices:
                    spec["choices"] = json_value(list(p.choices))
                if p.item_choices:
                    spec["item_choices"] = json_value(list(p.item_choices))
                for bound in ("minimum", "maximum"):
                    if getattr(p, bound) is not None:
                        spec[bound] = json_value(getattr(p, bound))
                if p.unit:
                    spec["unit"] = p.unit
                spec["range"] = p.range_text()
                spec["doc"] = p.doc
                params[key] = spec
            records.append({
                "kind": kind, "name": name, "arity": entry.arity if kind == "node" else None,
                **({"alias_of": entry.alias_of} if entry.alias_of else {}),
                "plugin": entry.plugin, "module": entry.module, "summary": entry.summary,
                "params": params, "reads": list(entry.reads), "writes": list(entry.writes),
                **({"slots": dict(entry.slots), "rebind_params": json_value(dict(entry.rebind_params))}
                   if kind == "world" and (entry.slots or entry.rebind_params) else {}),
                **({"requires": [c.__name__ for c in entry.requires]} if entry.requires else {}),
                **({"provides": [c.__name__ for c in entry.provides]} if entry.provides else {}),
                **({"worlds": list(entry.worlds)} if entry.worlds else {}),
                **({"targets": list(accepted_targets(entry.target))}
                   if kind == "primitive" and accepted_targets(entry.target) else {}),
            })
    return records


def cmd_nodes(args: argparse.Namespace) -> int:
    from bt_clutter.registry import KINDS, default_registry

    kinds = [args.kind] if args.kind else list(KINDS)
    records = node_records(kinds)
    if args.json:
        print(json.dumps(records, indent=2))
        return EXIT_OK
    for kind in kinds:
        print(f"== {kind}s ==")
        for rec in (r for r in records if r["kind"] == kind):
            shape = f" [{rec['arity']}]" if rec["arity"] and rec["arity"] != "leaf" else ""
            print(f"{rec['name']}{shape} — {rec['summary']}  (plugin {rec['plugin']})")
            if rec.get("alias_of"):
                continue  # its parameters are listed under the new name
            for pname, p in rec["params"].items():
                doc = f"  {p['doc']}" if p["doc"] else ""
                default = "required" if p["required"] else json.dumps(p["default"])
                bounds = f" {p['range']}" if p["range"] else ""
                print(f"    {pname}: {p['type']} = {default}{bounds}{doc}")
            if rec["reads"]:
                print(f"    reads: {', '.join(rec['reads'])}")
            if rec["writes"]:
                print(f"    writes: {', '.join(rec['writes'])}")
            if rec.get("targets"):  # the target kinds a primitive accepts
                print(f"    targets: {', '.join(rec['targets'])}")
            for what in ("requires", "provides", "worlds"):  # capabilities; a pipeline's worlds
                if rec.get(what):
                    print(f"    {what}: {', '.join(rec[what])}")
            if rec.get("slots") or rec.get("rebind_params"):
                print("    --world " + rec["name"] + " gives a tree: " + ", ".join(
                    [f"{k}={v}" for k, v in rec.get("slots", {}).items()]
                    + [f"world param {k}={v}" for k, v in rec.get("rebind_params", {}).items()]))
        print()
    for error in default_registry().errors:
        print(f"warning: {error}", file=sys.stderr)
    return EXIT_OK


def _mount(sub: argparse._SubParsersAction, table: dict[str, tuple[str, str]], group: str) -> None:
    for name, (module, help_text) in table.items():
        # Options go to the module's own parser (see cmd_module), so none here.
        parser = sub.add_parser(name, help=help_text, add_help=False)
        parser.set_defaults(module=module, prog=f"bt-clutter {group} {name}", about=help_text)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bt-clutter", description=__doc__.splitlines()[0],
        epilog="exit status: 0 success, 1 the tree failed or ran out of ticks, 2 invalid "
               "input, 3 an error outside any node or an output that could not be written "
               "(full disk), 130 interrupted, 143 terminated (SIGTERM)")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a tree on its world",
                         description="Run a YAML tree on its world; a summary at the end.")
    run.add_argument("tree", help="tree file (YAML) or shipped tree name (see 'bt-clutter trees')")
    run.add_argument("--scene", help="scene / grid file, or a shipped one's name, for the tree's "
                     "world (default: built-in)")
    run.add_argument("--seed", type=_count(0, "a non-negative integer"), default=0,
                     help="seed fixing the whole run: every random stream derives from it "
                          "(default 0)")
    run.add_argument("--pin", action="append", type=_pin, metavar="STREAM=N",
                     help="fix one random stream: perception=0 (every observation's RANSAC "
                          "from default_rng(0)), nodes=seed (every sampling node from one "
                          "default_rng(--seed)), scene=N, sensor=N, node:PATH=N; both "
                          "perception=0 and nodes=seed: the randomness before the streams")
    run.add_argument("--record", metavar="PATH.rrd", help="write a rerun recording")
    live = run.add_argument_group("live viewing (each combines with --record)")
    live.add_argument("--view", action="store_true",
                      help="spawn the native rerun viewer and stream the run to it (needs a display)")
    live.add_argument("--serve-web", type=_count(1, "a port number"), nargs="?", const=9090,
                      default=None, metavar="PORT",
                      help="serve the run over gRPC and host the web viewer on PORT "
                           "(default 9090) while it goes on, for a headless machine")
    live.add_argument("--grpc-port", type=_count(1, "a port number"), default=9876,
                      metavar="PORT", help="with --serve-web: the gRPC server's port (default 9876)")
    live.add_argument("--bind", default="127.0.0.1", metavar="ADDR",
                      help="with --serve-web: the address to serve on (default 127.0.0.1; "
                           "0.0.0.0 serves other machines)")
    live.add_argument("--connect", metavar="ADDR",
                      help="stream to a running viewer: rerun+http://HOST:PORT/proxy, HOST:PORT "
                           "or a port of this machine")
    run.add_argument("--max-ticks", type=_count(1, "a positive number of ticks"), default=None,
                     help="stop after N ticks (default 200000)")
    run.add_argument("--json", metavar="PATH", help="write the run summary as JSON")
    run.add_argument("--primitive", action="append", type=_slot_impl, metavar="SLOT=IMPL",
                     help="rebind a primitive slot for this run (name or package.module:Class)")
    run.add_argument("--param", action="append", type=_key_value, metavar="KEY=VALUE",
                     help="override a tree parameter (typed by its default)")
    run.add_argument("--world-param", action="append", type=_key_value, metavar="KEY=VALUE",
                     help="override a world parameter")
    run.add_argument("--world", metavar="TYPE", help="run the tree on another world type; its "
                     "slots get that world's default bindings (see 'bt-clutter nodes --kind world')")
    run.add_argument("--gui", action="store_true", help="pybullet GUI (needs a display)")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.set_defaults(func=cmd_run)

    trees = sub.add_parser("trees", help="list the shipped trees")
    trees.set_defaults(func=cmd_trees)

    validate = sub.add_parser("validate", help="check tree, scene, grid, shelf scene or context "
                              "files without running them, each by its own rules")
    validate.add_argument("files", nargs="+", help="files, or shipped names")
    validate.add_argument("--kind", choices=("tree", "scene", "grid", "shelf", "context"),
                          help="check the files as this kind (default: told by their keys "
                          "or folder)")
    validate.add_argument("--primitive", action="append", type=_slot_impl, metavar="SLOT=IMPL")
    validate.add_argument("--world", metavar="TYPE", help="check the trees rebound to another "
                          "world type (as 'run --world' does)")
    validate.add_argument("--world-param", action="append", type=_key_value, metavar="KEY=VALUE")
    validate.set_defaults(func=cmd_validate)

    render = sub.add_parser("render", help="draw a tree (terminal, or .dot/.svg/.png/.pdf)")
    render.add_argument("tree")
    render.add_argument("-o", "--output", help="output file: .dot, or .svg/.png/.pdf "
                        "(those need graphviz)")
    render.add_argument("--param", action="append", type=_key_value, metavar="KEY=VALUE",
                        help="a tree parameter, as for run (shown substituted)")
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

    from bt_clutter.programs.init_plugin import add_parser as add_init_parser
    add_init_parser(sub)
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
    except OSError as exc:  # results, tables or figures that cannot be written (full disk)
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"error: cannot write the output: {exc.strerror or exc}{where}", file=sys.stderr)
        out = getattr(options, "out", None)
        if out:  # an experiment: its rows are whole in the results file (engine.run_sweep)
            print(f"the rows written are kept in {out}: once there is space, continue with "
                  f"the same command and --resume, or redraw the tables with `bt-clutter "
                  f"experiment report {out}`", file=sys.stderr)
        return EXIT_ERROR


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if getattr(args, "module", None):
        args.rest = rest
    elif rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    try:
        code = int(args.func(args))
        sys.stdout.flush()  # a closed pipe shows here, not in Python's exit handler
    except KeyboardInterrupt as stop:  # before or after a run's tick loop
        reason = getattr(stop, "reason", "interrupted")
        print(reason, file=sys.stderr)
        code = EXIT_TERMINATED if "SIGTERM" in reason else EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (`bt-clutter nodes | head -1`): stop quietly, and keep
        # Python from complaining again when it flushes stdout at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        code = EXIT_OK
    if abandoned():  # a writer still blocked (a full disk): exit handlers would wait on it
        exit_now(code)
    return code


if __name__ == "__main__":
    sys.exit(main())
