"""The stages of loading a tree file, one concern per module, over one shared
:class:`~bt_clutter.loading.state.LoadState`; :func:`bt_clutter.loader.load_tree`
runs them.

* :mod:`~bt_clutter.loading.source` — reading files, top-level sections, plain values;
* :mod:`~bt_clutter.loading.parameters` — ``params:``, ``$name`` substitution, checking
  values against declared parameters;
* :mod:`~bt_clutter.loading.world` — the world a tree binds and the capabilities
  nodes and primitives require of it;
* :mod:`~bt_clutter.loading.bindings` — primitive slots;
* :mod:`~bt_clutter.loading.blackboard` — initial values, inputs, read/write wiring;
* :mod:`~bt_clutter.loading.build` — nodes and includes;
* :mod:`~bt_clutter.loading.hooks` — what a node kind's ``on_load`` hook sees.

No stage knows a particular node type: what only one kind of node checks (the
``primitive`` node's slot, ``observe``'s pipeline) is that kind's ``on_load`` hook.
"""
