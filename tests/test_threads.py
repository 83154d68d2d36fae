"""A command's thread pools on a busy machine (torchlight.threads): the programs running beside it are
counted from the run queue, and the pools take the cores they leave."""
import os
import subprocess
import sys
import time

import torch

from torchlight import threads


def test_busy_processes_are_counted_and_leave_their_cores():
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        time.sleep(0.5)
        assert threads.others_running() >= 2  # the spinners at least (whatever else runs beside them)
        cores = len(os.sched_getaffinity(0))
        assert 1 <= threads.free_cores() <= max(1, cores - 2)
    finally:
        for p in spinners:
            p.kill()
            p.wait()


def test_a_thread_count_the_user_set_is_left_alone(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    before = torch.get_num_threads()
    assert threads.fit_threads_to_load() is None and torch.get_num_threads() == before


def test_the_command_sizes_its_pools_to_the_free_cores(tmp_path):
    """A command started beside a busy process takes the cores left (torch's pool, and OMP_NUM_THREADS for
    open3d's and its children), and one on its own all of them."""
    probe = ("import os, torch; from torchlight.threads import fit_threads_to_load, free_cores; "
             "n = fit_threads_to_load(); print(n, torch.get_num_threads(), os.environ['OMP_NUM_THREADS'])")
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    cores = len(os.sched_getaffinity(0))
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(cores)]
    try:
        time.sleep(0.5)
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True).stdout
    finally:
        for p in spinners:
            p.kill()
            p.wait()
    chosen, torch_threads, omp = out.split()
    assert chosen == torch_threads == omp == "1"  # every core was taken: one thread
