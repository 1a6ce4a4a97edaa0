"""Rule logging: every rule's log says what it read, wrote, counted, skipped, and its wall time."""

from __future__ import annotations

import logging
import sys
import time
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def rule_logging(log_path: str | Path | None, rule: str):
    logger = logging.getLogger("neoflyby")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    fmt = logging.Formatter("%(asctime)s %(levelname)s [" + rule + "] %(message)s")
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_path:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(log_path, mode="w"))
    for h in handlers:
        h.setFormatter(fmt)
        logger.addHandler(h)
    t0 = time.perf_counter()
    logger.info("started")
    try:
        yield logger
    except BaseException:
        logger.exception("failed after %.1f s", time.perf_counter() - t0)
        raise
    else:
        logger.info("finished in %.1f s", time.perf_counter() - t0)
    finally:
        for h in handlers:
            logger.removeHandler(h)
            h.close()


class Progress:
    """Counts items with rate and ETA, logged every ``every_s`` seconds (and at the end); on an interactive
    terminal (stderr is a TTY) a tqdm bar shows the same count live."""

    def __init__(self, logger: logging.Logger, total: int, what: str, every_s: float = 10.0):
        self.logger, self.total, self.what, self.every = logger, total, what, every_s
        self.done = 0
        self.t0 = self.last = time.perf_counter()
        self.bar = None
        if sys.stderr.isatty() and total > 0:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=what, file=sys.stderr, leave=False, dynamic_ncols=True)

    def counted(self, items):
        """Yield ``items``, counting each one done when the loop asks for the next (or ends)."""
        for x in items:
            yield x
            self.update()

    def update(self, n: int = 1) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
            if self.done >= self.total:
                self.bar.close()
        now = time.perf_counter()
        if now - self.last >= self.every or self.done >= self.total:
            self.last = now
            rate = self.done / max(now - self.t0, 1e-9)
            eta = (self.total - self.done) / rate if rate > 0 else float("inf")
            self.logger.info("%s: %d/%d (%.1f/s, ETA %.0f s)", self.what, self.done, self.total, rate, eta)
