"""The valve figures (mesh, modes, flow fields) drawn in a second process while the run
solves its cycles (issue 16: ``reedsim run`` with an empty stage cache).

The figures of a valve need only its geometry, mesh, modes and flow table, which are there
before the first cycle; drawing them (matplotlib, about 2 s of the run) on the other core
while this process loads the kernels and solves the cycles shortens the run by that much.
:func:`start` writes the task (pickled: the run's own objects, read back by its own child)
into a temporary folder and starts ``python -m reedsim.report.draw TASK OUT``, a plain
subprocess (no fork: the same on every platform); :meth:`Drawing.result` waits for it and
reads the figures back. A child that fails gives ``None``, and the caller draws in-process:
the figures are the same bytes either way (the same code on the same data), only the time
differs.
"""

from __future__ import annotations

import logging
import pickle
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

logger = logging.getLogger(__name__)

#: longest wait for the drawing process [s] (about 3 s on a free core)
WAIT_S = 300.0


class Drawing:
    """A drawing process started by :func:`start`."""

    def __init__(self, proc: subprocess.Popen, folder: Path, keys: dict[str, str]):
        self._proc, self._folder, self.keys = proc, folder, keys

    def result(self) -> dict | None:
        """``{figure key: PNGs}`` of the valves, or ``None`` when the child failed."""
        if self._proc is None:
            return None
        proc, self._proc = self._proc, None
        t0 = time.perf_counter()
        try:
            proc.wait(timeout=WAIT_S)
            if proc.returncode != 0:
                err = (self._folder / "stderr").read_text(errors="replace").strip()
                logger.warning("report: the drawing process failed (exit %s: %s); drawing "
                               "in-process", proc.returncode,
                               err.splitlines()[-1] if err else "no message")
                return None
            with open(self._folder / "figures.pickle", "rb") as fh:
                figures = pickle.load(fh)
            logger.info("report: waited %.2f s for the drawing process",
                        time.perf_counter() - t0)
            return {self.keys[valve]: pngs for valve, pngs in figures.items()}
        except (OSError, subprocess.TimeoutExpired, pickle.UnpicklingError, EOFError) as exc:
            logger.warning("report: no figures from the drawing process (%s); drawing "
                           "in-process", exc)
            proc.kill()
            proc.wait()
            return None
        finally:
            shutil.rmtree(self._folder, ignore_errors=True)

    def close(self) -> None:
        """Stop the child if it still runs and remove its folder."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        shutil.rmtree(self._folder, ignore_errors=True)


def start(parts, keys: dict[str, str], renderer: str) -> Drawing | None:
    """Draw ``_render_valve(parts, valve, renderer)`` for each valve of ``keys`` (valve ->
    figure key) in a child process; ``None`` when it cannot be started."""
    folder = Path(tempfile.mkdtemp(prefix="reedsim-draw-"))
    try:
        with open(folder / "task.pickle", "wb") as fh:
            pickle.dump((parts, list(keys), renderer), fh, protocol=pickle.HIGHEST_PROTOCOL)
        with open(folder / "stderr", "wb") as err:
            proc = subprocess.Popen(
                [sys.executable, "-m", "reedsim.report.draw", str(folder)],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err)
    except (OSError, pickle.PicklingError, TypeError, AttributeError) as exc:
        logger.info("report: cannot start the drawing process (%s); drawing in-process", exc)
        shutil.rmtree(folder, ignore_errors=True)
        return None
    return Drawing(proc, folder, keys)


def _main(folder: str) -> None:
    from reedsim.report import _render_valve

    folder = Path(folder)
    with open(folder / "task.pickle", "rb") as fh:
        parts, valves, renderer = pickle.load(fh)   # written by this run's parent
    figures = {valve: _render_valve(parts, valve, renderer) for valve in valves}
    with open(folder / "figures.pickle.tmp", "wb") as fh:
        pickle.dump(figures, fh, protocol=pickle.HIGHEST_PROTOCOL)
    Path(folder / "figures.pickle.tmp").replace(folder / "figures.pickle")


if __name__ == "__main__":
    _main(sys.argv[1])
