"""Progress of a known number of jobs on stderr: a ``tqdm`` bar on a terminal, one plain line per finished job
when piped or redirected (a log then reads ``label: [3/8] what  1.2 s``, with no carriage returns)."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """``total`` jobs, ``label`` in front; :meth:`update` after each finished job with a short text (what
    finished). ``show`` False: silent. ``stream`` None: the ``sys.stderr`` of the moment. ``piped_lines``: when
    piped, at most that many lines, evenly spread (for many quick steps such as an animation's frames, where a
    line each would flood a log); None: one per job."""

    def __init__(self, total: int, label: str, unit: str = "job", show: bool = True, stream=None,
                 piped_lines: int | None = None) -> None:
        self.total, self.label, self.show, self.done = total, label, show, 0
        self.piped_lines, self.lines = piped_lines, 0
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self.bar = None
        if show and total and _isatty(self.stream):
            from tqdm import tqdm  # only where a bar is drawn

            self.bar = tqdm(total=total, desc=label, unit=unit, file=self.stream, dynamic_ncols=True, leave=True)

    def update(self, text: str = "") -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.update(1)
        elif self.show and self._line_due():
            width = len(str(self.total))
            print(f"{self.label}: [{self.done:>{width}}/{self.total}] {text}  {time.perf_counter() - self.t0:.1f} s",
                  file=self.stream, flush=True)

    def _line_due(self) -> bool:
        if self.piped_lines is None:
            return True
        due = self.done * self.piped_lines >= (self.lines + 1) * self.total
        self.lines += due
        return due

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no such method, or a closed stream
        return False
