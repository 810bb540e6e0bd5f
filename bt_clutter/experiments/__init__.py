"""Experiments that reproduce the thesis' tables and figures by running trees many times.

* :mod:`bt_clutter.experiments.engine` -- the experiment engine: seeded jobs, a backend,
  a results file appended per finished job, ``--resume`` (docs/experiments.md);
* :mod:`bt_clutter.experiments.backends` -- local worker processes or Ray tasks;
* :mod:`bt_clutter.experiments.results` -- the ``results.jsonl`` format;
* :mod:`bt_clutter.experiments.progress` -- done / failed / remaining, episodes per minute, ETA;
* :mod:`bt_clutter.experiments.report` -- ``bt-clutter experiment report DIR``;
* :mod:`bt_clutter.experiments.stats` -- mean/std tables, paired t-tests, Markdown tables;
* :mod:`bt_clutter.experiments.sorting` -- chapter 2: naive vs manipulation-aided sorting
  (Table 2.1, Figs. 2.16-2.18), ``bt-clutter experiment sorting``;
* :mod:`bt_clutter.experiments.exploration` -- chapter 3 grid experiments (Figs 3.4-3.7);
* :mod:`bt_clutter.experiments.perception` -- perception accuracy in the task world.

Submodules are imported on use: importing this package pulls in nothing heavy.
"""
