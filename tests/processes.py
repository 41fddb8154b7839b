"""Test helpers for real child processes: what they listen on, and stopping a whole tree."""

from __future__ import annotations

import os
import threading
from contextlib import contextmanager

import psutil


def listening(pid: int) -> set[tuple[str, int]]:
    """(ip, port) of every TCP socket a process and its children listen on."""
    try:
        root = psutil.Process(pid)
        procs = [root] + root.children(recursive=True)
    except psutil.NoSuchProcess:
        return set()
    out = set()
    for p in procs:
        try:
            out |= {(c.laddr.ip, c.laddr.port) for c in p.net_connections(kind="inet")
                    if c.status == psutil.CONN_LISTEN}
        except psutil.NoSuchProcess:
            pass
    return out


def kill_tree(pid: int) -> None:
    try:
        root = psutil.Process(pid)
    except psutil.NoSuchProcess:
        return
    procs = root.children(recursive=True) + [root]
    for p in procs:
        try:
            p.kill()
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(procs, timeout=10)


@contextmanager
def children_listening(every_s: float = 0.05):
    """While the block runs, collect (ip, port) of every socket this process's children listen on."""
    seen: set[tuple[str, int]] = set()
    done = threading.Event()

    def watch():
        me = psutil.Process(os.getpid())
        while not done.is_set():
            for child in me.children(recursive=True):
                seen.update(listening(child.pid))
            done.wait(every_s)

    t = threading.Thread(target=watch)
    t.start()
    try:
        yield seen
    finally:
        done.set()
        t.join()
