"""The bus libraries' log messages, each kind shown once and its repeats counted.

python-can and canopen log at WARNING from inside their loops: over socketcand every
partial TCP read is "Got incomplete message => waiting for more data", and a gateway
that is down gives "Failed to connect to server" many times a second -- 100 to 300 lines
of a run's output, burying what gonio itself says.  While a command runs (cli.main),
their loggers write through one handler whose filter lets the first message of each kind
through and counts the rest; when the command ends, one line per kind says how often it
came.  A kind is the message up to its first colon, '<' or digit, so "Invalid Frame: < frame
601 ... >" is one kind whatever the frame.
"""
from __future__ import annotations

import contextlib
import logging
import re
import sys
import threading

LIBRARY_LOGGERS = ("can", "canopen")
_KIND_END = re.compile(r"[:<\d]")


def message_kind(record: logging.LogRecord) -> tuple[str, int, str]:
    """(logger, level, the message's fixed start): what repeats of one message share."""
    text = record.getMessage()
    return record.name, record.levelno, _KIND_END.split(text, 1)[0].strip() or text[:40]


class RepeatSummary(logging.Filter):
    """Passes the first record of each kind (message_kind), counts the rest; summary()
    gives one line per kind that repeated."""

    def __init__(self):
        super().__init__()
        self._lock = threading.Lock()     # the libraries log from their receive threads too
        self.seen: dict[tuple, int] = {}

    def filter(self, record: logging.LogRecord) -> bool:
        kind = message_kind(record)
        with self._lock:
            n = self.seen.get(kind, 0)
            self.seen[kind] = n + 1
        return n == 0

    def summary(self) -> list[str]:
        with self._lock:
            return [f"{name}: {text!r} {n - 1} more time{'s' if n > 2 else ''} (shown once)"
                    for (name, _, text), n in self.seen.items() if n > 1]


@contextlib.contextmanager
def library_logs_summarised(stream=None, loggers=LIBRARY_LOGGERS):
    """While the block runs, the `loggers` (and their children) write WARNING and above to
    `stream` (default: sys.stderr as it is now), each kind of message once; at the end,
    a line per kind that repeated.  The loggers are left as they were found."""
    stream = stream or sys.stderr
    handler = logging.StreamHandler(stream)
    handler.setLevel(logging.WARNING)
    handler.setFormatter(logging.Formatter("%(name)s: %(message)s"))
    repeats = RepeatSummary()
    handler.addFilter(repeats)
    before = {}
    for name in loggers:
        lg = logging.getLogger(name)
        before[name] = lg.propagate
        lg.addHandler(handler)
        lg.propagate = False          # not a second time through the root's (or Python's last-resort) handler
    try:
        yield repeats
    finally:
        for name in loggers:
            lg = logging.getLogger(name)
            lg.removeHandler(handler)
            lg.propagate = before[name]
        for line in repeats.summary():
            print(line, file=stream)
