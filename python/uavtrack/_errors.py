"""Exception classes of :mod:`uavtrack`.

Bad input (a scenario, a plan, an option) raises :class:`InputError`, a
:class:`ValueError` whose message names the key at fault, worded as the
command-line tool words it (``uav[0].speed_min: must be > 0, got 0``). A
numerical failure inside a computation raises :class:`NumericalError`. A
bug inside the native code (a Rust panic) raises :class:`InternalError`
rather than crashing the interpreter. All three derive from
:class:`UavtrackError`, and all pickle (they cross Dask workers).
"""

from __future__ import annotations

__all__ = ["UavtrackError", "InputError", "NumericalError", "InternalError"]


class UavtrackError(Exception):
    """Base class of every error raised by uavtrack."""


class InputError(UavtrackError, ValueError):
    """Bad input: the message names the key or keyword at fault
    (the command-line tool exits with status 2 on the same input)."""


class NumericalError(UavtrackError, ArithmeticError):
    """A computation produced a non-finite number or could not proceed."""


class InternalError(UavtrackError, RuntimeError):
    """An internal error of the native library (a bug: please report it)."""


for _cls in (UavtrackError, InputError, NumericalError, InternalError):
    _cls.__module__ = "uavtrack"


def _checkpoint() -> None:
    """Called by the native module every 20 ms while a computation runs: a
    line of Python code, so that an asynchronous exception raised in the
    waiting thread (``KeyboardInterrupt`` sent with
    ``PyThreadState_SetAsyncExc``) is delivered and cancels the work."""
    for _ in range(1):
        pass
