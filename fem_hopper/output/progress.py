"""Progress on stderr for the long commands: a bar on a terminal, lines in a log.

On a terminal (stderr a TTY) the long commands (``run``, ``compare``, ``verify``,
``chart``) show a tqdm bar; written to a file or a pipe they print an increment
line at most every 0.2 s once a run has lasted a second, so that a log still
says where a run got to; ``--quiet`` silences both.

Example
-------
>>> import io
>>> from fem_hopper.output.progress import Bar
>>> with Bar(3, "checks", quiet=False, stream=io.StringIO()) as bar:
...     for _ in range(3):
...         bar.step("one done")
>>> bar.n
3
"""

from __future__ import annotations

import sys
import time

from tqdm import tqdm

# u1_bar reached of u1_bar_max, then the increment, stage, load and Newton iterations
RUN_BAR = "{desc}: {percentage:3.0f}%|{bar:20}| u1_bar {n:.4g}/{total:.4g} [{elapsed}]{postfix}"


def _is_terminal(stream) -> bool:
    return bool(getattr(stream, "isatty", lambda: False)())


class Progress:
    """Increment progress of one run: a bar over u1_bar on a terminal, else lines.

    Cut-backs add increments to the plan, so a line counts converged increments and
    shows the load reached against the final one, not a step "of" a total.
    ``stream`` defaults to the current ``sys.stderr``.
    """

    def __init__(self, quiet, total, u1_bar_max, label="", stream=None):
        self.quiet, self.total, self.u1_bar_max = quiet, total, u1_bar_max
        self.label = label
        self.stream = stream
        self.t0 = self.last = time.perf_counter()
        self.bar = None

    def _out(self):
        return sys.stderr if self.stream is None else self.stream

    def __call__(self, state):
        if self.quiet:
            return
        out = self._out()
        if _is_terminal(out):
            if self.bar is None:
                self.bar = tqdm(total=self.u1_bar_max, desc=self.label or "run", file=out,
                                leave=False, bar_format=RUN_BAR)
            self.bar.n = min(state.u1_bar, self.u1_bar_max)
            self.bar.set_postfix_str(f"increment {state.step}, {state.stage}, load "
                                     f"{state.load_factor:.3g}, newton {state.iterations}")
            return
        now = time.perf_counter()
        if now - self.t0 < 1.0 or now - self.last < 0.2:
            return
        self.last = now
        prefix = f"{self.label}: " if self.label else ""
        # cut steps add increments to the plan: past it, say so instead of "51 of 45"
        plan = (f"of {self.total} planned" if state.step <= self.total
                else f"{self.total} planned, cut steps add more")
        print(f"{prefix}increment {state.step:5d} ({plan})  {state.stage:12s} "
              f"load = {state.load_factor:.3g}  u1_bar = {state.u1_bar:.5g} of "
              f"{self.u1_bar_max:.5g}  newton = {state.iterations}", file=out)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class Bar:
    """A bar over ``total`` units of work on a terminal; on a file or pipe each
    ``step(message)`` prints its message as a line; nothing with ``quiet``."""

    def __init__(self, total, desc, quiet=False, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.quiet, self.n = quiet, 0
        self.bar = tqdm(total=total, desc=desc, file=self.stream, leave=False) \
            if not quiet and _is_terminal(self.stream) else None

    def step(self, message="", n=1):
        self.n += n
        if self.bar is not None:
            self.bar.update(n)
            self.bar.set_postfix_str(message)   # refreshes the bar
        elif message and not self.quiet:
            print(message, file=self.stream, flush=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()
        return False
