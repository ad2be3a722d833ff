"""Interruptions wait for an import to finish (tracker.commands.interrupts): a signal that
arrives while a module's top level runs is raised once the import has returned, so the module
is whole in sys.modules; outside imports it is raised at once, as Python's own handler does."""

from __future__ import annotations

import os
import signal
import sys
import time

import pytest

from tracker.commands.compare import Interrupted
from tracker.commands.interrupts import importing, interrupt_after_imports, restore

pytestmark = pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="needs an interval timer")

MODULE = """
import os, signal, time
os.kill(os.getpid(), signal.{name})
t = time.monotonic()
while time.monotonic() - t < 0.2:  # bytecode runs: an undeferred signal is raised here
    pass
done = True
"""


@pytest.fixture
def module_path(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))

    def write(name: str, signame: str) -> str:
        (tmp_path / f"{name}.py").write_text(MODULE.format(name=signame))
        return name

    yield write


def _wait_for_the_timer() -> None:
    t = time.monotonic()
    while time.monotonic() - t < 1.0:
        pass


def test_a_signal_inside_an_import_is_raised_after_it(module_path):
    name = module_path("mod_sigint_deferred", "SIGINT")
    previous = interrupt_after_imports([signal.SIGINT])
    try:
        with pytest.raises(KeyboardInterrupt):
            __import__(name)
            _wait_for_the_timer()
        assert sys.modules[name].done is True
    finally:
        restore(previous)
        sys.modules.pop(name, None)


def test_without_the_handler_the_import_breaks_off(module_path):
    """The case the handler exists for: Python's own handler interrupts the module midway."""
    name = module_path("mod_sigint_default", "SIGINT")
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            __import__(name)
        assert name not in sys.modules
    finally:
        signal.signal(signal.SIGINT, previous)


def test_outside_an_import_the_signal_is_raised_at_once_as_made():
    previous = interrupt_after_imports([signal.SIGTERM], Interrupted)
    try:
        with pytest.raises(Interrupted) as caught:
            os.kill(os.getpid(), signal.SIGTERM)
            _wait_for_the_timer()
        assert caught.value.signum == signal.SIGTERM
    finally:
        restore(previous)


def test_nested_handlers_share_the_deferred_signal(module_path):
    """Ctrl-C deferred under an inner handler set (compare's SIGTERM inside the CLI's SIGINT)."""
    name = module_path("mod_sigint_nested", "SIGINT")
    outer = interrupt_after_imports([signal.SIGINT])
    try:
        inner = interrupt_after_imports([signal.SIGTERM], Interrupted)
        try:
            with pytest.raises(KeyboardInterrupt) as caught:
                __import__(name)
                _wait_for_the_timer()
            assert not isinstance(caught.value, Interrupted)
            assert sys.modules[name].done is True
        finally:
            restore(inner)
    finally:
        restore(outer)
        sys.modules.pop(name, None)


def test_restore_puts_back_the_handlers_and_stops_the_timer():
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGALRM)}
    previous = interrupt_after_imports([signal.SIGINT])
    assert signal.getsignal(signal.SIGINT) is not before[signal.SIGINT]
    signal.setitimer(signal.ITIMER_REAL, 5.0)
    restore(previous)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert {s: signal.getsignal(s) for s in before} == before


def test_importing_sees_the_import_machinery_in_the_callers():
    assert importing(sys._getframe()) is False
    assert importing(None) is False
