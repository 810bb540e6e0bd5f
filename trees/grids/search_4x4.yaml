# Object search: the target T hides behind two objects in its column.
# bt-clutter run trees/explore.yaml --scene trees/grids/search_4x4.yaml --param stop_when=target
name: search-4x4
layout:
  - ". T . ."
  - "o o . o"
  - ". o o ."
  - "o . . o"
