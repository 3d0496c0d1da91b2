"""The GIL is released while armctl works: another Python thread keeps
running through a batch of solves and through a move."""

import threading
import time

import numpy as np

import armctl
from conftest import SO101, wait_moving


class Counter(threading.Thread):
    """Counts as fast as Python can, until stopped."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.count = 0
        self.running = True

    def run(self) -> None:
        while self.running:
            self.count += 1


def counted_during(work: "object") -> tuple[int, float]:
    counter = Counter()
    counter.start()
    time.sleep(0.05)
    start = counter.count
    t0 = time.perf_counter()
    assert callable(work)
    work()
    elapsed = time.perf_counter() - t0
    counted = counter.count - start
    counter.running = False
    counter.join()
    return counted, elapsed


def counting_rate() -> float:
    """Counts a second with nothing else running."""
    counted, elapsed = counted_during(lambda: time.sleep(0.3))
    return counted / elapsed


def test_a_thread_counts_while_another_solves_100000_targets(so101: armctl.Config) -> None:
    rng = np.random.default_rng(3)
    targets = np.array([0.2, 0.0, 0.15]) + rng.normal(0, 0.03, (100_000, 3))
    alone = counting_rate()
    counted, elapsed = counted_during(lambda: so101.solve_many(targets))
    # Holding the GIL, the counter would not count at all until the call
    # returned; released, it counts on the other core nearly as fast as
    # alone (a third is the bar, for a loaded machine).
    assert elapsed > 0.2, elapsed
    assert counted > 0.33 * alone * elapsed, (counted, alone * elapsed)


def test_a_thread_counts_through_single_solves(so101: armctl.Config) -> None:
    def solves() -> None:
        for _ in range(3000):
            so101.solve((0.25, 0.1, 0.2))

    counted, elapsed = counted_during(solves)
    assert counted > 0, "the counter never ran during 3000 solves"


def test_a_second_thread_solves_while_the_first_drives(so101: armctl.Config) -> None:
    solved: list[bool] = []
    driving = threading.Event()

    def solver() -> None:
        driving.wait(5)
        while driving.is_set():
            solved.append(so101.solve((0.25, 0.1, 0.2)).reached)

    helper = threading.Thread(target=solver)
    helper.start()
    with armctl.Arm.open(so101, dry_run=True) as arm:
        arm.pose({"shoulder_pan": -90.0}, wait=True)
        driving.set()
        moved = arm.pose({"shoulder_pan": 90.0}, wait=True)
        driving.clear()
    helper.join()
    assert moved.arrived
    assert len(solved) > 20 and all(solved)


def test_a_stop_from_another_thread_ends_a_long_move_at_once() -> None:
    # A GUI or a watchdog stops the arm while the main thread waits on a
    # move of many seconds: the move comes to a controlled stop within a
    # cycle, the waiting call returns "interrupted", and stop() returns.
    with armctl.Sim(SO101) as sim, armctl.Arm.open(SO101, port=sim.port) as arm:
        arm.pose({"shoulder_pan": -80.0}, wait=True)
        stopped: dict[str, float] = {}

        def stopper() -> None:
            # Once the move is under way (the main thread waits on it).
            wait_moving(sim, 1)
            t0 = time.perf_counter()
            arm.stop()
            stopped["took_s"] = time.perf_counter() - t0

        thread = threading.Thread(target=stopper)
        thread.start()
        t0 = time.perf_counter()
        # 160° at the follower's speed cap: seconds of motion.
        moved = arm.pose({"shoulder_pan": 80.0}, wait=True, timeout=30)
        waited_s = time.perf_counter() - t0
        thread.join(timeout=5)
        assert not thread.is_alive()
        assert moved.outcome == "interrupted", moved
        assert moved.arrived is False
        assert waited_s < 1.5, waited_s
        assert stopped["took_s"] < 1.0, stopped
        # At rest short of the goal, and the arm works on.
        pan = arm.positions()["shoulder_pan"]
        assert -80.0 < pan < 70.0, pan
        again = arm.pose({"shoulder_pan": 0.0}, wait=True)
        assert again.outcome == "arrived"


def test_a_stop_with_nothing_moving_or_on_a_closed_arm_returns() -> None:
    arm = armctl.Arm.open(SO101, dry_run=True, fresh=True)
    arm.stop()
    arm.close()
    arm.stop()
