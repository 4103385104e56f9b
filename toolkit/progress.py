"""The progress protocol of every long call: ``progress(done, total)``.

A long call (a simulation, a sweep, a batch of chunks, a problem run) given a ``progress``
callback calls it now and then with how many of its ``total`` units of work are done
(``0 ≤ done ≤ total``, ``total ≥ 1``); the units are the call's own (servo periods, swept
stiffnesses, chunks). :func:`part` hands one of several equal parts of the work to a sub-call.
"""

from __future__ import annotations

from collections.abc import Callable

Progress = Callable[[int, int], None]
"""``progress(done, total)``: ``done`` units of work of ``total`` finished."""


def part(progress: Progress | None, k: int, parts: int) -> Progress | None:
    """The callback of part ``k`` of ``parts`` equal parts (0-based): a sub-call's
    ``(done, of)`` is reported to ``progress`` as ``(k · of + done, parts · of)``; None stays None."""
    if progress is None:
        return None

    def report(done: int, of: int) -> None:
        progress(k * of + done, parts * of)

    return report
