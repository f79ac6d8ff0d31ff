"""What the command prints after a run: one screen, one fact a line (SPEC, "The app")."""

import math

from mnhs_taichi.runtime import on_cpu


def _metres(grid_map, result) -> str:
    """The endpoints in the map frame's metres, on a map with a scale: the path's own ends (a metre
    endpoint is kept exactly), else the cells' centres."""
    if not grid_map.has_scale:
        return ""
    ends = result.path[[0, -1]] if result.feasible else [[c + 0.5 for c in result.start], [c + 0.5 for c in result.goal]]
    (sx, sy), (gx, gy) = grid_map.to_world(ends)
    return f" = ({sx:.3f}, {sy:.3f}) -> ({gx:.3f}, {gy:.3f}) m"


def summary(grid_map, result, arch: str, out, path_out=None) -> str:
    """The one-screen summary of a run: map, route, result, search, notes, times, files."""
    config = result.config
    timings = result.timings
    stages = ", ".join(f"{k} {v:.2f}" for k, v in timings.items() if k != "total" and v > 0)
    state = {"found": "found", "no path": "NO PATH FOUND", "interrupted": "interrupted"}[result.status.value]
    if result.feasible:
        length = f"length {result.length:.2f} px"
        if grid_map.has_scale:
            length += f" = {result.length * grid_map.resolution:.3f} m"
        if math.isfinite(result.ea_length) and config.refine and result.ea_length != result.length:
            length += f" (EA best {result.ea_length:.2f} px before refinement)"
    else:
        length = "no collision-free path"
    lines = [
        f"map        {grid_map.name} ({grid_map.width}x{grid_map.height})  planner {config.planner}  "
        f"arch {arch}  seed {result.seed}",
        f"route      start {result.start} -> goal {result.goal}" + _metres(grid_map, result)
        + (f", robot radius {config.radius:g} px" if config.radius else "")
        + (f" = {config.radius * grid_map.resolution:g} m" if config.radius and grid_map.has_scale else ""),
        f"result     {state}: {length}",
    ]
    if config.planner == "ea":
        count = len(result.history)
        beta = f"beta {result.beta}" + (f" (grown from {config.beta})" if result.beta != config.beta else "")
        individuals = f"{result.legs} individuals per leg" if result.legs else f"{config.population} individuals"
        lines.append(f"search     {count} generation{'s' * (count != 1)} x {individuals}, {beta}, alpha {config.alpha}")
    elif config.planner == "exact":
        how = "the route through the rows of free cells, pulled taut (no holes in the map: no search)"
        if result.expanded:
            how = (f"Polyanya's interval search on the rows of free cells, {result.expanded} intervals "
                   "expanded" if on_cpu() else
                   f"A* on the convex-corner visibility graph, {result.expanded} corners expanded")
        lines.append(f"search     exact: {how}")
    else:
        lines.append(f"search     grid MNHS, alpha {config.alpha}: {result.expanded} cells expanded")
    lines.extend(f"note       {note}" for note in result.notes)
    lines.append(f"time       {timings['total']:.2f} s ({stages})")
    lines.append(f"recording  {out}")
    if path_out is not None:
        lines.append(f"path file  {path_out}")
    return "\n".join(lines)


def sim_summary(result, metrics: dict, out, metrics_path=None) -> str:
    """What the command prints after a scenario run: the outcome, the lower bound, collisions,
    re-plans and their latency, the files."""
    scenario = result.scenario
    latency = {k: "-" if v is None else f"{v:.1f}" for k, v in metrics["replan_ms"].items()}
    outcome = (f"reached the goal in {metrics['time_to_goal']:.2f} s" if result.reached
               else f"did not reach the goal in {scenario.time_limit:g} s")
    bound = metrics["lower_bound_time"]
    return (f"{scenario.name} (re-planning {result.replanner}, seed {result.seed}): {outcome} (lower bound "
            f"{'-' if bound is None else f'{bound:.2f}'} s), {metrics['collisions']} collisions, {metrics['replans']} "
            f"re-plans ({metrics['replans_found']} found a path), latency median {latency['median']} ms, "
            f"p95 {latency['p95']} ms"
            + (f", {metrics['real_time_factor']:.1f}x real time" if metrics["real_time_factor"] else "")
            + ("" if result.checked_until is None else f"\ninterrupted at {result.trajectory[-1, 0]:g} s of simulated "
               f"time; the collision check covered the run up to {result.checked_until:g} s")
            + f"\nrecording: {out}" + (f"\nmetrics: {metrics_path}" if metrics_path else ""))
