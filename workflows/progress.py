"""Progress of a study: runs done/total and the running solves' own progress lines.

The display reads the run directories (stage markers, ``solve.progress`` that the solve
stage refreshes from the solver's stderr), not Snakemake's output, so it shows the same
thing for the local and the Slurm executor. On a terminal it is a rich Live table; in a
log (CI, tests) it prints a line when something changes.
"""

from __future__ import annotations

import time
from pathlib import Path

from rich.console import Console
from rich.live import Live
from rich.table import Table

from .stages import STAGES, read_json


def run_state(run_dir: Path, since: float = 0.0) -> tuple[str, str]:
    """(state, detail): state is 'done', 'failed', a stage name running, or 'waiting'.

    A stage counts as running when its log was written after ``since`` (the driver's
    start) and its marker is not there yet.
    """
    for stage in STAGES:
        marker = run_dir / f"{stage}.json"
        if marker.exists():
            try:
                status = read_json(marker).get("status")
            except (OSError, ValueError):
                return stage, ""
            if status != "ok":
                return "failed", f"{stage}"
            continue
        log = run_dir / f"{stage}.log"
        try:
            running = log.stat().st_mtime >= since
        except OSError:
            running = False
        if running:
            detail = ""
            if stage == "solve":
                prog = run_dir / "solve.progress"
                try:
                    detail = prog.read_text(encoding="utf-8").strip() if prog.exists() else ""
                except OSError:
                    detail = ""
            return stage, detail
        return "waiting", ""
    return "done", ""


class Progress:
    def __init__(self, root: Path, run_ids, enabled: bool = True, console: Console | None = None):
        self.root = Path(root)
        self.run_ids = list(run_ids)
        self.enabled = enabled
        self.console = console or Console(stderr=True)
        self.live: Live | None = None
        self.last: dict[str, tuple[str, str]] = {}
        self.t0 = time.time()
        self.stale_logs = {
            rid: {
                s: (self.root / rid / f"{s}.log").stat().st_mtime
                for s in STAGES
                if (self.root / rid / f"{s}.log").exists()
            }
            for rid in self.run_ids
        }

    def __enter__(self):
        if self.enabled and self.console.is_terminal:
            self.live = Live(self._table({}), console=self.console, refresh_per_second=2)
            self.live.__enter__()
        return self

    def __exit__(self, *exc):
        if self.live is not None:
            self.live.__exit__(*exc)
        elif self.enabled:
            states = self._states()
            self.console.print(self._summary(states))

    def _states(self) -> dict[str, tuple[str, str]]:
        return {rid: run_state(self.root / rid, self.t0 - 1.0) for rid in self.run_ids}

    def _summary(self, states) -> str:
        done = sum(1 for s, _ in states.values() if s == "done")
        failed = sum(1 for s, _ in states.values() if s == "failed")
        total = len(states)
        extra = f", {failed} failed" if failed else ""
        return f"runs done {done + failed}/{total}{extra} ({time.time() - self.t0:.0f} s)"

    def _table(self, states) -> Table:
        table = Table(title=self._summary(states), title_justify="left", expand=False)
        table.add_column("run")
        table.add_column("stage")
        table.add_column("progress", overflow="fold")
        for rid, (state, detail) in states.items():
            if state in STAGES:
                table.add_row(rid, state, detail)
        if states and all(s in ("done", "failed") for s, _ in states.values()):
            table.add_row("(all runs)", "report", "")
        return table

    def update(self) -> None:
        if not self.enabled:
            return
        states = self._states()
        if self.live is not None:
            self.live.update(self._table(states))
            return
        for rid, st in states.items():
            state, detail = st
            if self.last.get(rid) != st and state != "waiting":
                tail = f": {detail}" if detail else ""
                # plain text, one line: rich took "[runs done 0/1 (5 s)]" for markup and
                # dropped it, and wrapped the solver's line at 80 columns in a log
                self.console.print(
                    f"[{self._summary(states)}] {rid} {state}{tail}",
                    markup=False,
                    highlight=False,
                    soft_wrap=True,
                )
        self.last = states
