"""Graceful stops for a training run: SIGINT / SIGTERM ask the loop to stop after the update in
progress (the final checkpoint is then written); a second SIGINT interrupts at once."""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable


def install_stop_handlers(stop: Callable[[str], None], stopping: Callable[[], bool]) -> Callable[[], None]:
    """Calls stop(signal name) on SIGINT / SIGTERM (KeyboardInterrupt on a second SIGINT once
    stopping() is true); returns the function that restores the previous handlers. In the main
    thread only (elsewhere nothing is installed)."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def handler(signum, frame):
        if stopping() and signum == signal.SIGINT:
            raise KeyboardInterrupt
        stop(signal.Signals(signum).name)

    for sig in previous:
        signal.signal(sig, handler)

    def restore() -> None:
        for sig, h in previous.items():
            signal.signal(sig, h)

    return restore
