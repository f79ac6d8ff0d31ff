"""A real screenshot of a recording in the Rerun viewer, for the README.

    python benchmarks/screenshot.py recordings/maze.rrd [--generation 99] [--out benchmarks/results/viewer.png]
    python benchmarks/screenshot.py recordings/crowd.rrd --sim-time 4.0 --out benchmarks/results/dynamic_viewer.png

Runs the pip package's viewer headless (``rerun --headless``; on a machine without a GPU it needs a
software Vulkan driver, e.g. Debian's ``mesa-vulkan-drivers``), opens the recording, moves the
``generation`` timeline (or ``sim_time``, for a scenario's recording) and saves what the viewer paints.
"""

import argparse
import sys
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("recording", type=Path)
    parser.add_argument("--generation", type=int, default=99)
    parser.add_argument("--sim-time", type=float, help="seconds on the sim_time timeline (a scenario's recording)")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results" / "viewer.png")
    parser.add_argument("--port", type=int, default=9877)
    args = parser.parse_args()
    if not args.recording.exists():
        sys.exit(f"screenshot.py: error: {args.recording}: no such file")

    from rerun.experimental import ViewerClient

    viewer = ViewerClient.spawn(headless=True, port=args.port, hide_welcome_screen=True)
    try:
        viewer.open(str(args.recording.resolve()))
        time.sleep(3.0)
        if args.sim_time is not None:
            viewer.set_time("sim_time", duration=args.sim_time, play_state="paused")
        else:
            viewer.set_time("generation", sequence=args.generation, play_state="paused")
        time.sleep(2.0)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        viewer.save_screenshot(str(args.out.resolve()))
        print(args.out)
    finally:
        viewer.quit()


if __name__ == "__main__":
    main()
