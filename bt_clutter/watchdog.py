"""A time bound on every writer's flush and close: a full or hung disk never hangs a run.

Writes that can block without end -- rerun's recording stream flushing to a
full disk waits forever for a writer thread that has died, a network file
system can stop answering -- run through :func:`bounded`: in a daemon thread,
waited for at most ``seconds`` (the wait is interruptible, so SIGTERM and
Ctrl-C still stop the run). A call still blocked then is *abandoned*: the
thread is left behind and :func:`abandoned` names it. A process with abandoned
writers must end with :func:`exit_now` (``os._exit``): the interpreter's own
shutdown, and rerun's exit hook, would wait on them again.

    >>> bounded(lambda: 42, 1.0, "answering")
    42
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")

_ABANDONED: list[str] = []


class WriterTimeout(TimeoutError):
    """A write, flush or close that did not finish within its bound."""


def bounded(fn: Callable[[], T], seconds: float, what: str) -> T:
    """``fn()``, or :class:`WriterTimeout` when it has not returned after ``seconds``;
    an exception ``fn`` raises is raised here."""
    done = threading.Event()
    result: dict[str, Any] = {}

    def target() -> None:
        try:
            result["value"] = fn()
        except BaseException as exc:  # handed to the caller
            result["error"] = exc
        finally:
            done.set()

    thread = threading.Thread(target=target, name=f"bounded: {what}", daemon=True)
    thread.start()
    if not done.wait(seconds):
        _ABANDONED.append(what)
        raise WriterTimeout(f"{what} did not finish within {seconds:g} s")
    if "error" in result:
        raise result["error"]
    return result["value"]


def abandon(what: str) -> None:
    """Note a writer left in a state whose close or drop could block (a recording
    stream whose writer thread died): the process must end with :func:`exit_now`."""
    _ABANDONED.append(what)


def abandoned() -> list[str]:
    """The writes given up on in this process (still blocked in their threads)."""
    return list(_ABANDONED)


def exit_now(code: int) -> None:
    """End the process with ``code`` at once, after flushing stdout and stderr: no
    exit handler runs (one would wait on an abandoned writer)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)
