site_name: bt-clutter
site_description: A behaviour-tree task executive with reusable manipulation primitives for robots in clutter
docs_dir: docs
site_dir: build/site
strict: true
repo_name: bt-clutter
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
hooks:
  - scripts/mkdocs_hooks.py
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.details
plugins:
  - search
  - include-markdown
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [build/docs-stage]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            heading_level: 2
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
not_in_nav: |
  /results/log/*.md
# The tutorial's example files (docs/primitives.md shows them): sources, not pages.
exclude_docs: |
  /examples/
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guides:
      - Writing trees: writing-trees.md
      - Testing a tree: testing.md
      - Writing a primitive: primitives.md
      - Inspecting a run: viewer.md
      - Experiments: experiments.md
  - Tasks:
      - Sorting in clutter: tasks/sorting.md
      - Finding a brick: tasks/find-brick.md
      - Exploration in clutter: tasks/exploration.md
      - Object search on a shelf: tasks/shelf-search.md
      - Fetch after search: tasks/fetch.md
      - Contextual object search: tasks/contextual-search.md
  - How it works:
      - Sorting: methods/sorting.md
      - Exploration: methods/exploration.md
      - Shelf search: methods/shelf-search.md
      - Fetch after search: methods/fetch.md
      - Contextual search: methods/contextual-search.md
      - Depth noise: methods/depth-noise.md
  - Results:
      - Sorting: results/sorting.md
      - Perception: results/perception.md
      - Perception (perfect depth): results/perception-perfect-depth.md
      - Finding a brick: results/find-brick.md
      - Finding a brick (held-out scenes): results/find-brick-heldout.md
      - Exploration: results/exploration.md
      - Shelf search: results/shelf.md
      - Shelf search, crowded (7-8 objects): results/shelf-crowded.md
      - Shelf search, 3-6 objects (issue 23 check): results/shelf-crowded-small.md
      - Shelf search, 3-8 objects, 600 episodes: results/shelf-600.md
      - Shelf search, 600 episodes, perfect depth: results/shelf-600-perfect-depth.md
      - Fetch after search, 400 episodes: results/fetch-400.md
      - Fetch after search: results/fetch.md
      - Fetch after search (perfect depth): results/fetch-perfect-depth.md
      - Contextual search (grid): results/contextual.md
      - Contextual search vs POMCP: results/contextual-pomcp.md
      - Contextual search vs POMCP (10x simulations): results/contextual-pomcp-sims.md
      - Contextual search (shelf): results/contextual-shelf.md
      - Contextual search (4x3 shelf, target behind two): results/contextual-shelf-4x3.md
      - Contextual search (4x3 shelf, target behind one): results/contextual-shelf-4x3-depth1.md
      - Loopy BP accuracy: contextual-accuracy.md
  - Reference:
      - Contracts: contracts.md
      - Tree files: tree-format.md
      - Scene files: scene-format.md
      - Grid files: grid-format.md
      - Shelf scene files: shelf-format.md
      - Context files: context-format.md
      - Benchmarks: benchmarks.md
      - Development: development.md
  - API:
      - Executive: api/core.md
      - Beliefs: api/beliefs.md
      - Geometry: api/geometry.md
      - Planners: api/planners.md
      - Experiments: api/experiments.md
      - Worlds and viewer: api/sim.md
