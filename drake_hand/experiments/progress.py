"""Progress that reads well in both places it goes: a live tqdm bar on a terminal, and a plain
line every `period` s of wall time when stderr is redirected (a log file gets a few lines, not
thousands of carriage-return redraws)."""

from __future__ import annotations

import sys
import time


class LineProgress:
    """The tqdm calls the runners use (`update`, `n`, `refresh`, `set_postfix_str`, `close`),
    written as one line every `period` s and one at the end."""

    def __init__(self, total, desc: str = "", unit: str = "", period: float = 5.0,
                 file=None):
        self.total, self.desc, self.unit, self.period = total, desc.strip(), unit, period
        self.file = file if file is not None else sys.stderr
        self.n = 0
        self.postfix = ""
        self._t0 = time.monotonic()
        self._last = -float("inf")
        self._closed = False

    def set_postfix_str(self, s: str = "", refresh: bool = False) -> None:
        self.postfix = s
        if refresh:
            self.refresh()

    def update(self, k=1) -> None:
        self.n += k
        self.refresh()

    def refresh(self, force: bool = False) -> None:
        now = time.monotonic()
        if self._closed:
            return
        if force or now - self._last >= self.period:
            self._last = now
            self._write()

    def _write(self) -> None:
        elapsed = time.monotonic() - self._t0
        n = f"{self.n:g}" if isinstance(self.n, float) else str(self.n)
        total = f"{self.total:g}" if isinstance(self.total, float) else str(self.total)
        line = f"{self.desc}: {n}/{total} {self.unit} [{elapsed:.0f} s]"
        if self.postfix:
            line += f" {self.postfix}"
        print(line, file=self.file, flush=True)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._write()


def progress_bar(total, desc: str, unit: str, bar_format: str | None = None,
                 period: float = 5.0, file=None):
    """A tqdm bar when `file` (default stderr) is a terminal, a LineProgress otherwise."""
    file = file if file is not None else sys.stderr
    if hasattr(file, "isatty") and file.isatty():
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit=unit, bar_format=bar_format, file=file)
    return LineProgress(total, desc=desc, unit=unit, period=period, file=file)
