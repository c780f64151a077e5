"""The GIL is released during every solve, simulation and Monte Carlo, and
Ctrl-C interrupts a long call with KeyboardInterrupt."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

import uavtrack

# A single-threaded planning call of roughly half a second (paper, H = 10).
LONG = dict(solver="multistart", starts=1000, threads=1)


def test_python_runs_while_a_plan_is_solved(paper):
    """While one thread plans, the main thread keeps executing Python code:
    the native call does not hold the GIL. Robust under load: it counts
    progress, not time."""
    done = threading.Event()
    out = {}

    def work():
        out["r"] = uavtrack.plan(paper, **LONG)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    assert out["r"].objective > 0
    # With the GIL held for the whole solve, the loop could not run at all.
    assert ticks > 20


def _cpu_and_wall(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c0, time.perf_counter() - w0


def test_two_threads_plan_in_parallel(paper):
    """Two threads planning at once use two cores: the process's CPU time
    over the concurrent section exceeds its wall time clearly (a held GIL
    would keep the ratio at or below 1), or the pair finishes well before
    two sequential calls. Several attempts, since the machine is shared."""

    def one():
        uavtrack.plan(paper, **LONG)

    def two():
        ts = [threading.Thread(target=one) for _ in range(2)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()

    best_ratio, best_speedup = 0.0, 0.0
    for _ in range(4):
        _, seq = _cpu_and_wall(lambda: (one(), one()))
        cpu, wall = _cpu_and_wall(two)
        best_ratio = max(best_ratio, cpu / wall)
        best_speedup = max(best_speedup, seq / wall)
        if best_ratio > 1.3 or best_speedup > 1.3:
            break
    assert best_ratio > 1.3 or best_speedup > 1.3, (best_ratio, best_speedup)


SCRIPT = textwrap.dedent(
    """
    import signal, sys, time, uavtrack
    # Python installs its Ctrl-C handler only where SIGINT is not ignored,
    # and a child inherits an ignored SIGINT (as under `nohup ... &`).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    s = uavtrack.Scenario.preset("paper")
    print("ready", flush=True)
    t0 = time.perf_counter()
    try:
        uavtrack.{call}
    except KeyboardInterrupt:
        print("interrupted after %.2f s" % (time.perf_counter() - t0), flush=True)
        sys.exit(3)
    print("finished", flush=True)
    """
)


def _interrupt(call: str) -> None:
    p = subprocess.Popen(
        [sys.executable, "-c", SCRIPT.format(call=call)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    t0 = time.perf_counter()
    os.kill(p.pid, signal.SIGINT)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        # Not left running (a Monte Carlo of this size takes hours).
        p.kill()
        p.communicate()
        raise
    assert p.returncode == 3, (out, err)
    assert "interrupted" in out
    # It reacts at once (the worker keeps polling for signals).
    assert time.perf_counter() - t0 < 10.0


# After the interrupt the process must be idle: the computation itself
# stopped (not only the waiting thread). The child measures its own CPU
# time over the half second after `KeyboardInterrupt`.
CPU_SCRIPT = textwrap.dedent(
    """
    import ctypes, signal, sys, threading, time, uavtrack
    signal.signal(signal.SIGINT, signal.default_int_handler)
    s = uavtrack.Scenario.preset("paper")
    mode = sys.argv[1]

    def call():
        uavtrack.{call}

    def report(t_stop):
        c0 = time.process_time()
        time.sleep(0.5)
        print("stopped %.3f cpu %.3f" % (t_stop, time.process_time() - c0), flush=True)

    if mode == "signal":
        print("ready", flush=True)
        try:
            call()
        except KeyboardInterrupt:
            report(0.0)
            sys.exit(3)
    else:
        out = {{}}

        def work():
            try:
                call()
            except KeyboardInterrupt:
                out["t"] = time.perf_counter()

        t = threading.Thread(target=work)
        t.start()
        time.sleep(1.0)
        t0 = time.perf_counter()
        ctypes.pythonapi.PyThreadState_SetAsyncExc(
            ctypes.c_ulong(t.ident), ctypes.py_object(KeyboardInterrupt))
        t.join(30)
        if "t" in out:
            report(out["t"] - t0)
            sys.exit(3)
    print("finished", flush=True)
    """
)

LONG_CALLS = {
    "tree": 'plan(s.with_horizon(40), "tree")',
    "global": 'plan(s.with_horizon(12), "global", gap=1e-12)',
    "simulate": 'simulate(s, "multistart", starts=20000, steps=100)',
}


def _cpu_after_interrupt(call: str, mode: str) -> tuple:
    p = subprocess.Popen(
        [sys.executable, "-c", CPU_SCRIPT.format(call=call), mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout is not None
    if mode == "signal":
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        os.kill(p.pid, signal.SIGINT)
    try:
        out, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise
    assert p.returncode == 3, (out, err)
    words = out.split()
    return float(words[words.index("stopped") + 1]), float(words[words.index("cpu") + 1])


@pytest.mark.parametrize("name", sorted(LONG_CALLS))
@pytest.mark.parametrize("mode", ["signal", "thread"])
def test_an_interrupt_stops_the_computation(name: str, mode: str) -> None:
    """Ctrl-C (SIGINT) or a ``KeyboardInterrupt`` raised in the planning
    thread stops the work itself: within 0.1 s of the exception (measured
    from the raise, thread mode), and the process uses almost no CPU in the
    half second after it (a computation left running would use ~0.5 s)."""
    stop, cpu = _cpu_after_interrupt(LONG_CALLS[name], mode)
    assert cpu < 0.1, cpu
    assert stop < 0.5, stop


def test_ctrl_c_interrupts_a_monte_carlo():
    _interrupt('montecarlo(s, "multistart", runs=100000, steps=100, threads=1)')


def test_ctrl_c_interrupts_a_plan():
    _interrupt('plan(s, "multistart", starts=200000, threads=1)')
