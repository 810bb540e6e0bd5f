"""``bt-clutter init plugin DIR [--name NAME]``: a pip-installable plugin package to start from.

It writes what ``docs/primitives.md`` walks through: ``pyproject.toml`` with the
``bt_clutter.plugins`` entry point, one primitive module, one tree using it on the
``clock`` world (no display, a second to run) and one pytest file. The files are
the templates in ``plugin_template/`` with the example's name, ``nudge_plugin``,
replaced by NAME; ``docs/examples/nudge_plugin`` is the same package for that name
(a test keeps the two equal).
"""

from __future__ import annotations

import argparse
import importlib.util
import keyword
import re
import sys
from pathlib import Path

EXIT_OK, EXIT_INVALID = 0, 2
TEMPLATE = Path(__file__).with_name("plugin_template")
EXAMPLE_NAME = "nudge_plugin"
PACKAGE_DIR = "PACKAGE"  # the template's folder standing for the package


class InitError(ValueError):
    """The directory or name cannot be used; nothing was written."""


def default_name(directory: Path) -> str:
    """The package name a folder suggests: ``my-prims`` -> ``my_prims``."""
    return re.sub(r"\W", "_", directory.resolve().name.replace("-", "_")).lower()


def check_name(name: str) -> None:
    """A name the package can be imported by, and that no installed module has already."""
    if not re.fullmatch(r"[a-z_][a-z0-9_]*", name) or keyword.iskeyword(name):
        raise InitError(f"the plugin name must be a lowercase Python identifier "
                        f"(letters, digits, _), got {name!r}: pass --name")
    if importlib.util.find_spec(name) is not None:
        raise InitError(f"a module named {name!r} is already importable here: "
                        f"pass another --name")


def plugin_files(name: str) -> dict[Path, str]:
    """Relative path -> text of every file of the plugin package called ``name``."""
    files = {}
    for source in sorted(TEMPLATE.rglob("*.tmpl")):
        parts = source.relative_to(TEMPLATE).with_suffix("").parts
        relative = Path(*(name if part == PACKAGE_DIR else part for part in parts))
        text = source.read_text(encoding="utf-8")
        text = text.replace(EXAMPLE_NAME, name).replace(EXAMPLE_NAME.replace("_", "-"),
                                                        name.replace("_", "-"))
        files[relative] = text
    return files


def init_plugin(directory: Path, name: str | None = None) -> list[Path]:
    """Write the plugin package into ``directory`` (absent or empty); the paths written."""
    if directory.exists() and not directory.is_dir():
        raise InitError(f"{directory} exists and is not a directory")
    if directory.is_dir() and any(directory.iterdir()):
        raise InitError(f"{directory} is not empty: give a new or empty directory "
                        f"(nothing was written)")
    name = name or default_name(directory)
    check_name(name)
    written = []
    for relative, text in plugin_files(name).items():
        path = directory / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


def cmd_init_plugin(args: argparse.Namespace) -> int:
    directory = Path(args.dir)
    try:
        written = init_plugin(directory, args.name)
    except InitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:
        print(f"error: cannot write {exc.filename or directory}: {exc.strerror or exc}",
              file=sys.stderr)
        return EXIT_INVALID
    name = args.name or default_name(directory)
    for path in written:
        print(f"wrote {path}")
    print(f"\nnext:\n  cd {directory}\n  pip install -e .\n"
          f"  bt-clutter nodes --kind primitive   # lists {name}.nudge\n"
          f"  bt-clutter run trees/nudge.yaml\n  python -m pytest tests")
    return EXIT_OK


def add_parser(sub: argparse._SubParsersAction) -> None:
    """``init`` and its one kind so far, ``plugin``, on the CLI's subcommands."""
    init = sub.add_parser("init", help="start a new project: 'init plugin DIR' writes a "
                          "plugin package (one primitive, one tree, one test)")
    kinds = init.add_subparsers(dest="kind", required=True)
    plugin = kinds.add_parser("plugin", help="a pip-installable plugin package",
                              description="Write a pip-installable bt-clutter plugin into DIR "
                              "(new or empty): pyproject.toml with the bt_clutter.plugins entry "
                              "point, one primitive, one tree on the clock world, one test.")
    plugin.add_argument("dir", metavar="DIR", help="where to write it (new or empty)")
    plugin.add_argument("--name", help="the Python package name (default: DIR's name, "
                        "'-' as '_')")
    plugin.set_defaults(func=cmd_init_plugin)
