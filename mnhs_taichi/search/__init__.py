"""Multi-Neuron Heuristic Search (paper section III): the search core and its front ends.

- ``core``: the multi-band best-first search on any node numbering, and the specialised A*
  (``alpha = 1``) on a grid;
- ``mnhs``: the two front ends of SPEC, on an EA individual's graph (dense adjacency) and on the grid
  (4-, 8- or 16-connected);
- ``batch``: MNHS on a batch of small graphs at once (numpy), for the EA's generations.

Nothing here knows the EA, the simulator, Taichi or Rerun.
"""
