"""The paper's figure 1: MNHS solving the 9 x 10 maze, printed as the discovery-order grid of 1(b).

    python -m mnhs_taichi.demos.figure1 [--alpha 2]

Start top-left, goal bottom-right, 4-connected moves, heuristic = squared distance to the goal
(section III-A). Each free cell shows the order in which it was discovered (00 = never); the goal's
number is the count of nodes discovered when the search ends.
"""

import argparse

import numpy as np

from mnhs_taichi.search.mnhs import SearchResult, mnhs_grid

MAZE = """\
1 1 1 1 1 1 1 1 1 1
1 0 0 0 0 0 0 0 0 1
1 1 1 1 1 1 1 1 0 1
1 0 0 0 0 0 0 1 0 1
1 1 1 1 1 1 0 1 0 1
1 0 0 0 0 1 0 1 0 1
1 1 1 1 0 1 0 1 0 1
1 0 0 0 0 0 0 0 0 0
1 1 1 1 1 1 1 1 1 1"""
PAPER_GOAL_NUMBER = 41


def maze() -> np.ndarray:
    """Figure 1(a) as a bool grid (9 rows, 10 columns), True = path."""
    return np.array([[int(v) for v in row.split()] for row in MAZE.splitlines()], dtype=bool)


def solve(alpha: int = 2, stop: str = "optimal") -> SearchResult:
    free = maze()
    return mnhs_grid(free, (0, 0), (free.shape[1] - 1, free.shape[0] - 1), alpha=alpha, connectivity=4,
                     heuristic="squared", stop=stop)


def discovery_grid(result: SearchResult, shape) -> np.ndarray:
    grid = np.zeros(shape, dtype=int)
    for number, (x, y) in enumerate(result.order, start=1):
        grid[y, x] = number
    return grid


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")   # one line, no usage block


def _neurons(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def main(argv=None) -> None:
    parser = _Parser(prog="python -m mnhs_taichi.demos.figure1", description=__doc__.splitlines()[0])
    parser.add_argument("--alpha", type=_neurons, default=2, help="MNHS neurons, an integer >= 1 (default 2)")
    parser.add_argument("--stop", choices=("optimal", "first"), default="optimal")
    args = parser.parse_args(argv)
    free = maze()
    result = solve(args.alpha, args.stop)
    grid = discovery_grid(result, free.shape)
    for row in grid:
        print("\t".join(f"{v:02d}" for v in row))
    print(f"\nalpha {args.alpha}: path cost {result.cost:g}, {result.expanded} nodes expanded, goal discovered "
          f"as number {grid[-1, -1]} (the paper's figure 1(b): {PAPER_GOAL_NUMBER})")


if __name__ == "__main__":
    main()
