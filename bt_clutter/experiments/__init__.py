"""Experiments that reproduce the thesis' tables and figures by running trees many times.

* :mod:`bt_clutter.experiments.stats` -- mean/std tables, paired t-tests, Markdown tables;
* :mod:`bt_clutter.experiments.progress` -- a tiny progress bar on stderr;
* :mod:`bt_clutter.experiments.sorting` -- chapter 2: naive vs manipulation-aided sorting
  (Table 2.1, Figs. 2.16-2.18), mounted as ``bt-clutter experiment sorting``.

Submodules are imported on use: importing this package pulls in nothing heavy.
"""
