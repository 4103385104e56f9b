"""Runs one C compile for :mod:`toolkit.cache` and ties it to the life of the process that asked.

Started as ``python -I build_worker.py WORKDIR COMMAND...`` (the standard library only: it
is run by path, without importing ``toolkit``). It runs COMMAND (the compiler and its
arguments) in a process group of its own and waits for it; meanwhile a thread reads its
standard input, a pipe that only the parent holds. End of file before the compiler is done
means the parent has died (``kill -9`` included) or given up: the compiler's whole group
(the driver, ``cc1``, ``as``, ``ld``) is killed and WORKDIR removed, so that nothing is left
running and no build folder is left behind. The exit code is the compiler's (or 1).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading


def _watch_parent(compiler: subprocess.Popen, gone: threading.Event) -> None:
    try:
        while os.read(0, 4096):  # the raw descriptor: no buffered reader's lock at exit
            pass
    except OSError:
        pass
    gone.set()
    try:
        os.killpg(compiler.pid, signal.SIGKILL)
    except OSError:
        pass


def main(argv: list[str]) -> int:
    workdir, command = argv[0], argv[1:]
    with open(os.path.join(workdir, "compiler.log"), "wb") as log:
        compiler = subprocess.Popen(command, stdout=log, stderr=log, start_new_session=True)
    gone = threading.Event()
    threading.Thread(target=_watch_parent, args=(compiler, gone), daemon=True).start()
    code = compiler.wait()
    if gone.is_set():  # the parent died or gave up: leave nothing behind
        try:
            os.killpg(compiler.pid, signal.SIGKILL)  # the group's other members (cc1, as)
        except OSError:
            pass
        shutil.rmtree(workdir, ignore_errors=True)
        return 1
    return code


if __name__ == "__main__":
    os._exit(main(sys.argv[1:]))  # not sys.exit: the watching thread is blocked in a read
