"""The stepping planners (paper sections IV-V): the fused EA + MNHS :class:`~.planner.Planner` and
its parts (``ea``: operators and the rotated frame; ``fitness``: graphs and scores; ``seeding``: the
coarse-grid seed path and the first population; ``legs``: the leg-wise EA for long routes;
``final``: the reported path; ``refine``: pulling it taut), and the planners that answer in one
search (``oneshot``: the frame they share and the grid MNHS planner).

The engine never imports Rerun: observers receive events (``mnhs_taichi.events``).
"""
