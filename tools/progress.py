"""Progress for the long tools (gen_scenes.py solvable, tools/bench/run.py,
tools/soak.py): a tqdm bar on stderr when stderr is a terminal and CI is not
set, nothing otherwise (logs and CI stay clean). tqdm is pinned in
tools/requirements.txt (build/venv) and comes from Debian's python3-tqdm for
the system python3 (tools/install-deps.sh); without it, a plain counter.
"""
import os
import sys
import time


def wanted(stream=sys.stderr):
    """A bar only for a person: a terminal, and not under CI."""
    ci = os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")
    return stream.isatty() and not ci


class Progress:
    """bar = Progress(total, "scenes"); bar.update(1, ok=3); bar.write(msg); bar.close()."""

    def __init__(self, total=None, desc="", unit="it"):
        self.total, self.n, self.t0, self.last = total, 0, time.monotonic(), 0.0
        self.desc, self.bar, self.on = desc, None, wanted()
        if not self.on:
            return
        try:
            from tqdm import tqdm
            self.bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True, leave=False)
        except ImportError:
            self.bar = None

    def update(self, n=1, **postfix):
        self.n += n
        if self.bar is not None:
            if postfix:
                self.bar.set_postfix(postfix, refresh=False)
            self.bar.update(n)
        elif self.on and time.monotonic() - self.last > 0.2:
            self.last = time.monotonic()
            extra = " ".join(f"{k} {v}" for k, v in postfix.items())
            sys.stderr.write(f"\r{self.desc} {self.n}/{self.total or '?'} {extra}  ")
            sys.stderr.flush()

    def write(self, msg):
        """A line of text that does not break the bar."""
        if self.bar is not None:
            self.bar.write(msg, file=sys.stderr)
        else:
            if self.on:
                sys.stderr.write("\r\033[K")
            print(msg, file=sys.stderr, flush=True)

    def elapsed(self):
        return time.monotonic() - self.t0

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif self.on:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()
