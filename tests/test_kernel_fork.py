"""The kernels ``make test`` forks from a preloaded process (tools/kernel_fork.py) are, to a notebook,
what new kernels are: the same state wherever a module's import could have set it differently."""
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tools import kernel_fork  # noqa: E402

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the fork is used on Linux only")
# The fork is refused (and these tests would see new kernels) where numpy starts threads when imported or
# the hash seed is random; ``make test`` sets both, and there the tests run.
needs_make_test = pytest.mark.skipif(
    os.environ.get("PYTHONHASHSEED", "random") == "random" or os.environ.get("OPENBLAS_NUM_THREADS") != "1",
    reason="run by make test (PYTHONHASHSEED and OPENBLAS_NUM_THREADS=1 set)")

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"

# What a notebook could see of how its kernel was started, after importing what the notebooks import.
PROBE = r"""
import json, os, signal, sys, threading, warnings
import numpy as np, pandas as pd, matplotlib, matplotlib.pyplot as plt, scipy.stats, sklearn.cluster, numba
import vlmm
from pandas._config import config as _pd_config
ip = get_ipython()
state = {
    "pandas options": {k: repr(pd.get_option(k)) for k in sorted(_pd_config._registered_options)},
    "rcParams": {k: repr(v) for k, v in sorted(matplotlib.rcParams.items())},
    "backend": matplotlib.get_backend(), "interactive": plt.isinteractive(),
    "numpy print": repr(np.get_printoptions()), "numpy errors": repr(np.geterr()),
    "environ": dict(os.environ), "cwd": os.getcwd(), "argv": sys.argv[1:], "path": sys.path,
    "flags": repr(sys.flags), "hash": hash("vlmm"), "encoding": [sys.getdefaultencoding(), sys.stdout.encoding],
    "own session": os.getsid(0) == os.getpid() == os.getpgid(0),
    "signals": {s.name: repr(signal.getsignal(s)) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGCHLD,
                                                            signal.SIGPIPE, signal.SIGHUP)},
    "warning filters": [repr(f) for f in warnings.filters], "threads": sorted(t.name for t in threading.enumerate()),
    "shell": type(ip).__name__, "main": sys.modules["__main__"].__name__,
    "post_execute hooks": [getattr(f, "__qualname__", repr(f)) for f in ip.events.callbacks["post_execute"]],
    "formatters": sorted(ip.display_formatter.active_types),
    "numba target": numba.config.CPU_NAME, "threading layer": numba.config.THREADING_LAYER,
}
print(json.dumps(state, sort_keys=True, default=repr))
"""


def _start(launch):
    """Start a kernel as nbval does (its current-environment kernel, in notebooks/), through ``launch``."""
    from jupyter_client import KernelManager
    from jupyter_client.provisioning import local_provisioner
    from nbval.kernel import CURRENT_ENV_KERNEL_NAME, NbvalKernelspecManager
    saved, local_provisioner.launch_kernel = local_provisioner.launch_kernel, launch
    try:
        km = KernelManager(kernel_name=CURRENT_ENV_KERNEL_NAME, kernel_spec_manager=NbvalKernelspecManager())
        km.start_kernel(cwd=str(NOTEBOOKS), stderr=subprocess.DEVNULL)
    finally:
        local_provisioner.launch_kernel = saved
    kc = km.client()
    kc.start_channels()
    kc.wait_for_ready(timeout=60)
    return km, kc


def _run(launch, code):
    """Run ``code`` in a new kernel; what it printed, and the kind of process jupyter_client was given."""
    km, kc = _start(launch)
    try:
        out = []
        reply = kc.execute_interactive(code, timeout=120, output_hook=lambda msg: out.append(msg))
        errors = [m["content"]["traceback"] for m in out if m["msg_type"] == "error"]
        assert reply["content"]["status"] == "ok", "\n".join(sum(errors, []))
        text = "".join(m["content"]["text"] for m in out if m["msg_type"] == "stream"
                       and m["content"]["name"] == "stdout")
        return type(km.provisioner.process).__name__, text
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


def _original():
    from jupyter_client import launcher
    return launcher.launch_kernel


@pytest.fixture
def own_zygote():
    """A zygote of the test's own, started in the environment the test has set (and closed after it)."""
    with kernel_fork.own_zygote():
        yield


@needs_make_test
def test_forked_kernel_sees_what_a_new_kernel_sees(monkeypatch, own_zygote):
    # Without MPLBACKEND (make sets it to Agg), where ipykernel sets the inline backend before the first
    # cell, and with no ``%matplotlib`` line, as in 7 of the notebooks.
    monkeypatch.delenv("MPLBACKEND", raising=False)
    fresh_kind, fresh = _run(_original(), PROBE)
    forked_kind, forked = _run(kernel_fork.forking_launch_kernel(_original()), PROBE)
    assert (fresh_kind, forked_kind) == ("Popen", "ForkedKernel"), kernel_fork.fallbacks
    fresh, forked = json.loads(fresh), json.loads(forked)
    for state in (fresh, forked):
        assert state["environ"]["JPY_PARENT_PID"] == str(os.getpid())   # the kernel's parent, either way
        assert state.pop("argv")[0] == "-f"   # (and a connection file of its own)
        # The same filters; those the preloaded modules add come after the kernel's own one (a
        # RuntimeWarning about Trio) instead of before it, and no warning matches both.
        state["warning filters"] = sorted(state["warning filters"])
    fresh_env, forked_env = fresh.pop("environ"), forked.pop("environ")
    assert {k: (fresh_env.get(k), forked_env.get(k)) for k in set(fresh_env) | set(forked_env)
            if fresh_env.get(k) != forked_env.get(k)} == {}
    assert forked == fresh
    assert fresh["backend"] == "module://matplotlib_inline.backend_inline"


@needs_make_test
def test_forked_kernel_is_interrupted_and_killed_as_its_process_group():
    km, kc = _start(kernel_fork.forking_launch_kernel(_original()))
    try:
        process = km.provisioner.process
        assert isinstance(process, kernel_fork.ForkedKernel), kernel_fork.fallbacks
        assert os.getpgid(process.pid) == process.pid != os.getpgid(0)
        msg_id = kc.execute("import time; print('sleeping', flush=True); time.sleep(60)")
        while True:   # until the cell is running
            msg = kc.get_iopub_msg(timeout=30)
            if msg["parent_header"].get("msg_id") == msg_id and msg["msg_type"] == "stream":
                break
        km.interrupt_kernel()   # SIGINT to its process group, as for a new kernel
        reply = kc.get_shell_msg(timeout=60)
        while reply["parent_header"].get("msg_id") != msg_id:
            reply = kc.get_shell_msg(timeout=60)
        assert reply["content"]["status"] == "error" and reply["content"]["ename"] == "KeyboardInterrupt"
        assert km.is_alive()
        os.killpg(process.pid, signal.SIGKILL)
        assert process.wait(timeout=30) == -signal.SIGKILL
        assert not km.is_alive()
    finally:
        kc.stop_channels()
        km.cleanup_resources()


def test_launches_it_cannot_fork_are_jupyter_clients_own():
    seen = []
    launch = kernel_fork.forking_launch_kernel(lambda cmd, **kw: seen.append(cmd) or "launched")
    kernel, quiet = [sys.executable, "-m", "ipykernel_launcher", "-f", "x.json"], subprocess.DEVNULL
    env = dict(os.environ, PYTHONHASHSEED="0")
    assert launch(["/bin/echo", "-m", "ipykernel_launcher"], env=env, stderr=quiet) == "launched"
    assert launch(kernel, env=env) == "launched"   # its standard error asked for: not /dev/null
    assert launch(kernel, env=env, stderr=quiet, stdout=subprocess.PIPE) == "launched"
    unseeded = {k: v for k, v in env.items() if k != "PYTHONHASHSEED"}
    assert launch(kernel, env=unseeded, stderr=quiet) == "launched"
    assert kernel_fork.fallbacks[-1] == "PYTHONHASHSEED is not set"
    # read at import: a forked kernel would not see it
    assert launch(kernel, env=dict(env, OMP_NUM_THREADS="7"), stderr=quiet) == "launched"
    assert "OMP_NUM_THREADS" in kernel_fork.fallbacks[-1]
    assert len(seen) == 5


@pytest.mark.parametrize("script, message", [
    ("import sys, time; sys.stdin.readline(); time.sleep(60)", "did not answer in 1 s"),
    ("import sys, time; sys.stdin.readline(); print('hello', flush=True); time.sleep(60)", "not understood"),
    ("import sys; sys.stdin.readline()", "exited"),
])
def test_a_zygote_that_does_not_answer_costs_a_fallback_not_a_hang(script, message):
    zygote = kernel_fork.Zygote([sys.executable, "-c", script])   # a stand-in that misbehaves
    try:
        with pytest.raises(OSError, match=message):
            zygote.ask(timeout=1, op="poll", pid=1)
        assert zygote.process.wait(timeout=10) is not None   # killed, or gone by itself
    finally:
        zygote.close()
