"""The engine runs with the interpreter's lock released: other Python threads go on meanwhile,
and threads solving side by side get the results they get one at a time."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor


def test_the_interpreter_runs_on_while_the_engine_computes(paper):
    done = threading.Event()
    span = {}

    def work():
        span["start"] = time.perf_counter()
        paper.sweep(164, method="backward", steps=10)
        span["end"] = time.perf_counter()
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    ticks = []
    while not done.is_set():
        # Pure Python work: it can only run while the engine does not hold the lock.
        sum(range(200))
        ticks.append(time.perf_counter())
    worker.join()
    # The middle half of the call is deep inside the engine: holding the lock, the engine would
    # leave this loop no tick there at all.
    start, end = span["start"], span["end"]
    quarter = (end - start) / 4
    inside = sum(1 for t in ticks if start + quarter < t < end - quarter)
    assert inside > 10, (inside, len(ticks), end - start)


def test_threads_solving_side_by_side_agree_with_one_at_a_time(paper):
    horizons = [5, 20, 50, 80, 120, 164]
    alone = [paper.solve(T).to_dict() for T in horizons]
    with ThreadPoolExecutor(max_workers=3) as pool:
        together = list(pool.map(lambda T: paper.solve(T).to_dict(), horizons))
    assert together == alone
