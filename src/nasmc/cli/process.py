"""How every ``nasmc`` command behaves as a Unix process: errors, signals and standard output.

- Bad input (a :class:`~nasmc.errors.NasmcError`, a usage error, a warning under ``--strict``):
  one line on stderr, exit status 2.
- SIGINT, SIGTERM, SIGHUP: the signal becomes an exception (:class:`KeyboardInterrupt`,
  :class:`~nasmc.errors.Interrupted`), so every output being built is removed on the way out
  (:mod:`nasmc.common.output`); one line on stderr, exit status 128 + the signal's number
  (130, 143, 129), as a shell reports a process that a signal ended.
- A closed standard output (``nasmc ... | head -1``): no message, exit status 141 (128 + SIGPIPE),
  as for a Unix tool that a closed pipe ended; outputs not yet in place are removed.
- A standard output that cannot be written (``> /dev/full``, a full disk): one line on stderr,
  exit status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from typing import Any, NoReturn, TextIO

from ..errors import Interrupted, NasmcError, NasmcWarning, OutputError

#: Exit status when standard output was closed by its reader (128 + SIGPIPE).
EXIT_BROKEN_PIPE = 128 + 13
#: Exit status for bad input, and for an output that cannot be written.
EXIT_BAD_INPUT = 2

__all__ = ["EXIT_BAD_INPUT", "EXIT_BROKEN_PIPE", "OneLineParser", "run_command"]


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE (see PROG --help)`` and exit with status 2."""
        _say(f"{self.prog}: error: {message} (see {self.prog} --help)")
        sys.exit(EXIT_BAD_INPUT)


class _GuardedStream:
    """Standard output whose write errors are a :class:`BrokenPipeError` or an :class:`OutputError`."""

    def __init__(self, stream: TextIO | None) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        if self._stream is None:  # started with its descriptor 1 closed (``nasmc ... >&-``)
            raise OutputError("standard output", "it is closed", fix="run the command with an output")
        with _stdout_errors():
            return self._stream.write(text)

    def flush(self) -> None:
        if self._stream is None:
            return
        with _stdout_errors():
            self._stream.flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


@contextlib.contextmanager
def _stdout_errors() -> Iterator[None]:
    try:
        yield
    except BrokenPipeError:
        raise
    except OSError as error:
        reason = (error.strerror or str(error)).lower()
        raise OutputError("standard output", reason, fix="redirect it to a file on a disk with free space") from None


@contextlib.contextmanager
def _signals_as_exceptions() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`Interrupted` while the block runs (SIGINT already raises)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(number: int, frame: object) -> None:
        raise Interrupted(number)

    numbers = [getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name)]
    previous = {number: signal.signal(number, interrupt) for number in numbers}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def run_command(label: str, command: Callable[[], int]) -> int:
    """Run one command the Unix way (see the module's docstring) and return its exit status.

    Args:
        label: The command as the user typed it (``"nasmc run"``), for messages.
        command: Runs the command and returns its own exit status.
    """
    original = sys.stdout
    sys.stdout = _GuardedStream(original)  # type: ignore[assignment]
    try:
        with _signals_as_exceptions():
            status = command()
            sys.stdout.flush()
            return status
    except (NasmcError, NasmcWarning) as error:
        _say(f"{label}: error: {error}")
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        _silence(original)
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:
        _say(f"{label}: interrupted (SIGINT); unfinished outputs were removed")
        return 128 + signal.SIGINT
    except Interrupted as interrupted:
        name = signal.Signals(interrupted.signal_number).name
        _say(f"{label}: interrupted ({name}); unfinished outputs were removed")
        return 128 + interrupted.signal_number
    finally:
        if sys.stdout is not original:
            if original is not None:
                with contextlib.suppress(OSError, ValueError):
                    _flush_or_silence(original)
            sys.stdout = original


def _flush_or_silence(stream: TextIO) -> None:
    """Flush what is left; if that fails, drop it so the interpreter's exit does not complain."""
    try:
        stream.flush()
    except OSError:
        _silence(stream)


def _silence(stream: TextIO) -> None:
    """Point the stream's descriptor at /dev/null: the data still buffered goes nowhere, quietly."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, stream.fileno())
        os.close(null)


def _say(line: str) -> None:
    """One line on stderr, if stderr can still be written."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        print(line, file=sys.stderr, flush=True)
