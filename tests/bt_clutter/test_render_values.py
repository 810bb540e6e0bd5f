"""`bt-clutter render` shows what the tree will run: tree parameters substituted (in
names, values and the doc) and every decorator's values."""

from __future__ import annotations

import pydot

from bt_clutter.programs.cli import main
from bt_clutter.snapshot import params_text, substitute_text

TREE = """
    tree: deco
    doc: Tries $tries times, waits $limit s, repeats $n times ($unknown stays).
    world: clock
    primitives: {work: testing.scripted}
    params: {tries: 4, limit: 2.5, n: 3, stop: 7}
    root:
      sequence:
        - retry: {attempts: $tries, child: {primitive: {slot: work}}}
        - timeout: {seconds: $limit, child: success}
        - repeat: {successes: $n, child: success}
        - retry: {child: success}
        - condition: {name: moves left, key: moves, op: "<", value: $stop}
        - set: {key: moves, value: 0}
"""


def render(capsys, *args: str) -> list[str]:
    assert main(["render", *args]) == 0
    return capsys.readouterr().out.splitlines()


def test_render_substitutes_parameters_and_shows_decorator_values(write_tree, capsys):
    path = write_tree(TREE)
    lines = render(capsys, str(path), "--param", "n=5")
    assert lines[1] == "  Tries 4 times, waits 2.5 s, repeats 5 times ($unknown stays)."
    assert lines[2] == "  params: tries=4, limit=2.5, n=5, stop=7"
    tree = "\n".join(lines[4:])
    assert tree == "\n".join([
        "sequence",
        "├── retry  (attempts=4)",
        "│   └── work  (primitive)",
        "├── timeout  (seconds=2.5)",
        "│   └── success",
        "├── repeat  (successes=5)",
        "│   └── success",
        "├── retry  (attempts=3)",  # a decorator's default is shown too
        "│   └── success",
        "├── moves left  (condition key=moves, op=<, value=7)",
        "└── set  (key=moves, value=0)",
    ])


def test_the_dot_graph_carries_the_same_values(write_tree, tmp_path, capsys):
    path = write_tree(TREE)
    out = tmp_path / "t.dot"
    assert main(["render", str(path), "-o", str(out), "--param", "tries=9"]) == 0
    graph = pydot.graph_from_dot_data(out.read_text())[0]
    labels = [n.get_label().strip('"') for n in graph.get_nodes()
              if n.get_name() not in ("node", "graph", "edge")]
    assert "retry\\nattempts=9" in labels and "timeout\\nseconds=2.5" in labels
    assert "repeat\\nsuccesses=3" in labels
    assert "Tries 9 times" in graph.get_label()


def test_shipped_search_tree_shows_its_limits(capsys):
    lines = render(capsys, "shelf_search", "--param", "max_moves=7")
    assert "search until the target is seen  (repeat_until max=7)" in lines
    assert any("or when 7 moves are spent" in line for line in lines)
    assert not any("$max_moves" in line for line in lines)
    assert any(line.endswith("moves left  (condition key=moves, op=<, value=7)") for line in lines)
    assert any(line.endswith("plan with gain  (repeat_until max=2)") for line in lines)


def test_values_are_written_as_a_tree_file_writes_them():
    assert params_text({"memory": True, "p": None, "xs": [1, "a"], "m": {"k": 0.5}}) == (
        "memory=true, p=null, xs=[1, a], m={k: 0.5}")
    assert params_text({"slot": "push", "target": "move"}, "push") == "target=move"
    assert substitute_text("$a and $ab, $b", {"a": 1, "ab": False}) == "1 and false, $b"
