"""tracer.render.Workers: run_kernel's threads are started once and kept, more are started when a render
asks for more, every task runs on a thread of its own, and a forked child starts its own threads."""

import os
import threading

from tracer.render import Workers


def _run(workers: Workers, count: int) -> dict[int, int]:
    """Worker index -> the thread that ran it, for one start of `count` tasks."""
    seen, lock = {}, threading.Lock()

    def work(k):
        with lock:
            seen[k] = threading.get_ident()
    assert workers.start(work, count).wait(10)
    return seen


def test_the_threads_are_kept_between_renders_and_grow_on_demand():
    workers = Workers()
    first = _run(workers, 2)
    second = _run(workers, 3)
    assert sorted(first) == [0, 1] and len(set(first.values())) == 2
    assert sorted(second) == [0, 1, 2] and len(set(second.values())) == 3
    assert second[0] == first[0] and second[1] == first[1]
    assert threading.main_thread().ident not in second.values()


def test_the_event_waits_for_every_task():
    workers, release, done = Workers(), threading.Event(), []

    def work(k):
        if k == 1:
            release.wait(10)
        done.append(k)
    finished = workers.start(work, 2)
    assert not finished.wait(0.2)
    release.set()
    assert finished.wait(10) and sorted(done) == [0, 1]


def test_a_forked_child_starts_its_own_threads():
    workers = Workers()
    _run(workers, 2)
    pid = os.fork()
    if pid == 0:   # the child: the parent's threads are not here
        os._exit(0 if workers.start(lambda k: None, 2).wait(10) else 1)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
