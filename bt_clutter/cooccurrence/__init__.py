"""The co-occurrence model of contextual object search (thesis chapter 4), pure numpy.

* :mod:`.model` — categories, correlated groups, potential levels, distance bands;
* :mod:`.context_file` — the YAML context files (``docs/context-format.md``);
* :mod:`.mrf` — the fully connected pairwise MRF of eq. 4.1 over grid cells;
* :mod:`.evidence` — eq. 4.6's conditioning (known states, known occupied);
* :mod:`.lbp` — vectorised loopy belief propagation; :mod:`.lbp_batch` — many
  evidence sets at once; :mod:`.exact` — enumeration;
* :mod:`.gibbs` — sampling worlds from the MRF;
* :mod:`.target` — P_Y (eq. 4.3) and H(Y) (eq. 4.4);
* :mod:`.solver` — conditioned inference, cached by evidence;
  :mod:`.symmetry` — evidence sets equal up to renaming exchangeable categories;
* :mod:`.view` — what a world shows of a contextual grid.

The beliefs built on it (search state, contextual belief) live in
:mod:`bt_clutter.beliefs`.

Imports only numpy, scipy and the executive's core, so sim, perception and
planners can all use it.
"""
