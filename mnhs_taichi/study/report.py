"""A study's results, made from its storage alone, written to ``studies/<name>/``:

- ``trials.csv``: a row a complete trial: its parameters, both objectives and per family the mean
  ``length / exact optimum``, mean time, and the shares of runs that fell back to the seed path or
  found no path;
- ``runs.csv``: a row a run (trial x problem x seed);
- ``pareto.csv`` and ``pareto.png``: per family (and over all), the trials no other trial beats on
  both quality and time;
- ``heatmap_quality.png``, ``heatmap_time.png``, ``heatmap_fallback.png``: alpha x beta, per family;
- ``summary.md``: the paper's values against the recommended ones, per family, and the tables by
  alpha and by beta.

The recommended setting of a family is the fastest trial whose mean quality is within
:data:`QUALITY_SLACK` of the best quality any trial reached there. It beats the paper's values when
it is as short (to :data:`SAME_LENGTH`) and faster, or shorter and as fast. Every file is written whole and
then renamed into place, so a reader never sees half a file.
"""

import csv
import io
import math
from pathlib import Path

from optuna.trial import TrialState

from mnhs_taichi.output.files import write_atomic
from mnhs_taichi.study import space
from mnhs_taichi.study.runner import families, mean

QUALITY_SLACK = 1e-4
SAME_LENGTH = 1e-6
ALL = "all"
FAMILY_KEYS = ("ratio", "time_s", "fallback", "failed", "ea_ratio")
BETA_BINS = ((2, 3), (4, 6), (7, 10), (11, 14), (15, 24))   # for studies that sample beta freely


def rows(study) -> list[dict]:
    """One dict a complete trial: ``trial``, the six parameters, and per family (and ``all``)
    ``ratio``, ``time_s``, ``fallback``, ``failed``; ``paper`` marks the paper's values."""
    paper = space.paper_params()
    out = []
    for trial in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        params = {**paper, **trial.params}
        runs = trial.user_attrs["runs"]
        row = {"trial": trial.number, **params, "paper": params == paper, "families": families(runs),
               "runs": runs}
        fams = row["families"].values()
        row["families"][ALL] = {key: mean([f[key] for f in fams]) for key in FAMILY_KEYS}
        out.append(row)
    return out


def pareto(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both coordinates (both minimised)."""
    return [i for i, (q, t) in enumerate(points)
            if not any(q2 <= q and t2 <= t and (q2 < q or t2 < t) for q2, t2 in points)]


def recommend(trials: list[dict], family: str) -> dict:
    """The fastest trial within :data:`QUALITY_SLACK` of the family's best quality."""
    best = min(row["families"][family]["ratio"] for row in trials)
    near = [row for row in trials if row["families"][family]["ratio"] <= best + QUALITY_SLACK]
    return min(near, key=lambda row: row["families"][family]["time_s"])


def family_names(trials: list[dict]) -> list[str]:
    """The study's families, then ``all`` (their mean) when there are several."""
    names = [f for f in trials[0]["families"] if f != ALL] if trials else []
    return names + [ALL] if len(names) > 1 else names


def _beta_bin(beta: int, grid: bool) -> str:
    if grid:
        return str(beta)
    low, high = next(b for b in BETA_BINS if b[0] <= beta <= b[1])
    return f"{low}-{high}"


def write(study, out: Path, grid: bool) -> dict:
    """Write every result file into ``out``; returns the summary (per family: paper, recommended)."""
    out.mkdir(parents=True, exist_ok=True)
    trials = rows(study)
    if not trials:
        return {}
    names = family_names(trials)
    write_atomic(out / "trials.csv", _csv(
        ["trial", *space.PARAMS, "paper", "quality", "time_s"]
        + [f"{f}_{k}" for f in names for k in FAMILY_KEYS],
        [[r["trial"], *(r[p] for p in space.PARAMS), r["paper"], r["families"][ALL]["ratio"],
          r["families"][ALL]["time_s"]]
         + [r["families"][f][k] for f in names for k in FAMILY_KEYS]
         for r in trials]))
    run_keys = ["family", "problem", "seed", "found", "length", "optimum", "ratio", "ea_ratio", "fallback", "time_s"]
    write_atomic(out / "runs.csv", _csv(["trial", *space.PARAMS, *run_keys],
                                  [[r["trial"], *(r[p] for p in space.PARAMS), *(run[k] for k in run_keys)]
                                   for r in trials for run in r["runs"]]))
    front_rows, summary = [], {}
    for family in names:
        points = [(r["families"][family]["ratio"], r["families"][family]["time_s"]) for r in trials]
        for i in sorted(pareto(points), key=lambda i: points[i][1]):
            front_rows.append([family, trials[i]["trial"], *(trials[i][p] for p in space.PARAMS), *points[i]])
        paper = next((r for r in trials if r["paper"]), None)
        chosen = recommend(trials, family)
        summary[family] = {"paper": paper, "recommended": chosen,
                           "beats": paper is not None and beats(chosen, paper, family)}
    write_atomic(out / "pareto.csv", _csv(["family", "trial", *space.PARAMS, "ratio", "time_s"], front_rows))
    _plots(out, trials, names, grid)
    write_atomic(out / "summary.md", _markdown(study.study_name, trials, names, summary, grid))
    return summary


def beats(a: dict, b: dict, family: str) -> bool:
    """Is ``a`` at least as good as ``b`` on both objectives and better on one, lengths counted
    equal within :data:`SAME_LENGTH` (what the exact planner itself is checked to)?"""
    fa, fb = a["families"][family], b["families"][family]
    as_short = fa["ratio"] <= fb["ratio"] + SAME_LENGTH
    shorter = fa["ratio"] < fb["ratio"] - SAME_LENGTH
    return as_short and fa["time_s"] <= fb["time_s"] and (shorter or fa["time_s"] < fb["time_s"])


def _csv(header: list[str], body) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for line in body:
        writer.writerow(["" if v is None else repr(v) if isinstance(v, float) else v for v in line])
    return buffer.getvalue()




def cells(trials: list[dict], family: str, key: str, grid: bool) -> tuple[list[int], list[str], list[list[float]]]:
    """The alpha x beta table of ``key``'s mean over the trials in each cell (nan where none)."""
    alphas = list(range(space.RANGES["alpha"][0], space.RANGES["alpha"][1] + 1))
    betas = [str(b) for b in space.GRID["beta"]] if grid else [f"{lo}-{hi}" for lo, hi in BETA_BINS]
    table = []
    for alpha in alphas:
        line = []
        for beta in betas:
            values = [r["families"][family][key] for r in trials
                      if r["alpha"] == alpha and _beta_bin(r["beta"], grid) == beta]
            line.append(sum(values) / len(values) if values else math.nan)
        table.append(line)
    return alphas, betas, table


def _plots(out: Path, trials: list[dict], names: list[str], grid: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = names
    figure, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.6), squeeze=False)
    for ax, family in zip(axes[0], panels):
        points = [(r["families"][family]["time_s"], _excess(r["families"][family]["ratio"])) for r in trials]
        front = sorted(pareto([(q, t) for t, q in points]), key=lambda i: points[i][0])
        ax.scatter(*zip(*points), s=12, color="0.7", label="trials")
        ax.plot([points[i][0] for i in front], [points[i][1] for i in front], "o-", color="tab:blue", ms=4,
                label="Pareto front")
        for r, (t, q) in zip(trials, points):
            if r["paper"]:
                ax.scatter([t], [q], marker="*", s=120, color="tab:red", label="paper's values", zorder=3)
        ax.set(title=family, xlabel="mean planning time (s)", ylabel="mean length / exact optimum - 1",
               yscale="log")
    axes[0][0].legend(fontsize=7)
    figure.tight_layout()
    _save(figure, out / "pareto.png")
    for key, label in (("ratio", "length / exact optimum - 1 (colour: log10)"), ("time_s", "planning time (s)"),
                       ("fallback", "share of runs on the seed-path fallback")):
        figure, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.2), squeeze=False)
        for ax, family in zip(axes[0], panels):
            alphas, betas, table = cells(trials, family, key, grid)
            shown = [[math.log10(_excess(v)) if key == "ratio" else v for v in line] for line in table]
            image = ax.imshow(shown, cmap="viridis", aspect="auto", origin="lower")
            ax.set(title=family, xlabel="beta", ylabel="alpha", xticks=range(len(betas)), xticklabels=betas,
                   yticks=range(len(alphas)), yticklabels=alphas)
            for i, line in enumerate(table):
                for j, value in enumerate(line):
                    if not math.isnan(value):
                        ax.text(j, i, f"{value - 1:.0e}" if key == "ratio" else f"{value:.2f}", ha="center",
                                va="center", fontsize=6, color="w")
            figure.colorbar(image, ax=ax, shrink=0.8)
        # One family's panel is narrow: the title wraps instead of being clipped.
        figure.suptitle(f"mean {label}, by alpha and beta" if len(panels) > 1 else
                        f"mean {label},\nby alpha and beta", fontsize=10 if len(panels) > 1 else 8)
        figure.tight_layout()
        _save(figure, out / f"heatmap_{'quality' if key == 'ratio' else key.removesuffix('_s')}.png")


def plural(count: int, noun: str) -> str:
    """"1 run", "2 runs"."""
    return f"{count} {noun}" + ("" if count == 1 else "s")


def _excess(ratio: float) -> float:
    """How much longer than the optimum, floored where a log scale can show it."""
    return max(ratio - 1.0, 1e-9)


def _save(figure, path: Path) -> None:
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    plt.close(figure)
    write_atomic(path, buffer.getvalue())


def setting(row: dict) -> str:
    return ", ".join(f"{p} {row[p]:.3g}" if isinstance(row[p], float) else f"{p} {row[p]}" for p in space.PARAMS)


def _markdown(name: str, trials: list[dict], names: list[str], summary: dict, grid: bool) -> str:
    runs = len(trials[0]["runs"])
    lines = [f"# Study `{name}`: {plural(len(trials), 'complete trial')}, {plural(runs, 'run')} each", "",
             ("| family | paper: length / optimum | paper: time s | recommended | length / optimum | time s "
              "| fallback share | beats the paper's values |"),
             "|---|---:|---:|---|---:|---:|---:|---|"]
    for family in names:
        paper, chosen = summary[family]["paper"], summary[family]["recommended"]
        p = paper["families"][family] if paper else None
        c = chosen["families"][family]
        lines.append(f"| {family} | {p['ratio']:.6f} | {p['time_s']:.2f} | " if p else f"| {family} | - | - | ")
        lines[-1] += (f"{setting(chosen)} | {c['ratio']:.6f} | {c['time_s']:.2f} | {c['fallback']:.2f} | "
                      f"{'yes' if summary[family]['beats'] else 'no'} |")
    for key in ("alpha", "beta"):
        binned = key == "beta" and not grid
        lines += ["", f"## By {key} (the mean over the trials with that value{', in bins' if binned else ''})", "",
                  f"| family | {key} | trials | length / optimum | EA alone / optimum | time s | fallback share |",
                  "|---|---|---:|---:|---:|---:|---:|"]
        groups: dict[str, list[dict]] = {}
        for row in trials:
            groups.setdefault(_beta_bin(row[key], grid) if key == "beta" else str(row[key]), []).append(row)
        for family in names:
            for value in sorted(groups, key=lambda v: int(v.split("-")[0])):
                means = {k: mean([r["families"][family][k] for r in groups[value]]) for k in FAMILY_KEYS}
                lines.append(f"| {family} | {value} | {len(groups[value])} | {means['ratio']:.6f} | "
                             f"{means['ea_ratio']:.4f} | {means['time_s']:.2f} | {means['fallback']:.2f} |")
    return "\n".join(lines) + "\n"
