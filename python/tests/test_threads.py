"""The engine runs with the interpreter's lock released: other Python threads go on meanwhile,
and threads solving side by side get the results they get one at a time."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor


def test_the_interpreter_runs_on_while_the_engine_computes(paper):
    done = threading.Event()
    took = {}

    def work():
        t0 = time.perf_counter()
        paper.sweep(164, method="backward", steps=10)
        took["engine"] = time.perf_counter() - t0
        done.set()

    worker = threading.Thread(target=work)
    last = time.perf_counter()
    worker.start()
    ticks, longest = 0, 0.0
    while not done.is_set():
        # Pure Python work: it can only run while the engine does not hold the lock.
        sum(range(200))
        now = time.perf_counter()
        longest, last = max(longest, now - last), now
        ticks += 1
    worker.join()
    # Holding the lock, the engine would stall this loop for the whole call.
    assert ticks > 100, ticks
    assert longest < 0.5 * took["engine"], (longest, took)


def test_threads_solving_side_by_side_agree_with_one_at_a_time(paper):
    horizons = [5, 20, 50, 80, 120, 164]
    alone = [paper.solve(T).to_dict() for T in horizons]
    with ThreadPoolExecutor(max_workers=3) as pool:
        together = list(pool.map(lambda T: paper.solve(T).to_dict(), horizons))
    assert together == alone
