"""Start nbval's notebook kernels by forking them from a process that has already imported the stack.

Loaded by every pytest process (pyproject.toml's ``addopts``: ``-p tools.kernel_fork``). ``make test``
runs 23 notebooks under nbval, each in a new kernel, and each new kernel pays about 4-5 s of CPU before
its first cell's own work: starting Python and ipykernel (1.3 s), importing numpy and pandas (0.6 s),
matplotlib (0.7 s), scipy, numba and vlmm (1.2 s) and scikit-learn (1.3 s), and numba's first
compilation or cache load (0.5 s; measured with ``python -X importtime`` and per-cell timings). Here
each pytest worker starts one helper process (the "zygote") that imports those third-party modules
once, lets numba compile one trivial function, and waits; every kernel nbval asks for is a ``fork()``
of it that runs ``python -m ipykernel_launcher`` as a new process would. The library under test
(``vlmm``) is never imported by the zygote: each notebook imports it itself, in its own kernel.
``make bench`` times ``make test`` both ways (bench/timings.md).

What stays as it was: each notebook still has a process of its own (its own memory, globals and working
directory, numpy's global random state and ``random``'s drawn anew), in a session and process group of
its own as jupyter_client makes them, with the environment jupyter_client gives it; the kernel is the
same ipykernel started by the same command. What differs: modules the zygote imported are already in
``sys.modules`` when the first cell runs; the warning filters they install come after the kernel's own
one instead of before it; the variables they set in the environment on import (scikit-learn's
``KMP_DUPLICATE_LIB_OK`` and ``KMP_INIT_AT_FORK``) are set even for a notebook that does not import
them; and the kernel's standard output is ``/dev/null`` rather than the pytest worker's (ipykernel
sends what is written to it to the notebook either way).
tests/test_kernel_fork.py compares what a notebook can see (pandas' and matplotlib's settings, the
environment, signals, threads, warning filters, IPython's hooks, numba's target) in a new kernel and
in a forked one. And ``make figures`` runs every notebook in new kernels (``tools/execute.py``) while
nbval compares each cell's output with the stored one, so any effect of the preloading on a result
fails ``make test``: preloading pandas as a plain import did (pandas sets its table width at import from
whether it runs in a kernel), and is why ``_import_pandas`` exists.

The fork is used only where it is safe, and every other launch is jupyter_client's own:
- on Linux (``os.fork``, ``prctl``), for the command ``[sys.executable, "-m", "ipykernel_launcher", ...]``;
- when the environment asked for is the zygote's, apart from the two variables set per launch (below),
  so that nothing read at import time (thread counts, ``MPLBACKEND``, numpy's CPU features, numba's
  target) can differ; where ``MPLBACKEND`` is not set, the zygote sets it before importing matplotlib
  to what ipykernel sets before a kernel's first cell (matplotlib reads it when imported);
- when ``PYTHONHASHSEED`` is set (``make test`` sets it): a new kernel without it would draw a hash seed
  of its own, and a forked one cannot;
- when the kernel's standard input and output are left as they are and its standard error goes to
  ``/dev/null``, as nbval asks;
- while the zygote runs one thread (``/proc/self/task``), so no lock is copied held;
- unless ``VLMM_FORK_KERNELS=0``.
Why a launch was not forked is kept in ``fallbacks``.

The zygote dies with its pytest worker (``PR_SET_PDEATHSIG``) or when the worker closes its pipe, and
each kernel dies with the zygote, so an interrupted run leaves no process behind. The zygote ignores
Ctrl-C (its worker ends it); its kernels get Python's usual handler back. It answers on a copy of its
standard output taken before any import, so nothing a module prints can garble a reply; a reply that
does not come in time or cannot be read costs a fallback (and the zygote), never a hang.
"""
import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time

# Third-party modules the notebooks' kernels import (directly or through vlmm). Not those that look at
# their surroundings when imported, which in the zygote would be a plain Python process, not a kernel:
# matplotlib.pyplot, which installs IPython's hooks at import when it finds a shell (its heavy part, the
# font manager, is preloaded). pandas looks too, and is imported first, as a kernel would (`_import_pandas`).
PRELOAD = (
    "ipykernel.kernelapp", "ipykernel.ipkernel", "ipykernel.zmqshell",
    "numpy", "pandas",
    "matplotlib", "matplotlib.figure", "matplotlib.image", "matplotlib.font_manager",
    "matplotlib.backend_bases", "matplotlib.backends.backend_agg", "matplotlib.patches",
    "matplotlib.collections",
    "scipy", "scipy.linalg", "scipy.stats", "scipy.interpolate", "scipy.ndimage", "scipy.signal",
    "scipy.spatial", "scipy.spatial.distance", "scipy.spatial.transform", "scipy.cluster.hierarchy",
    "scipy.optimize", "scipy.special",
    "sklearn", "sklearn.cluster", "sklearn.decomposition", "sklearn.linear_model", "sklearn.utils",
    "sklearn.exceptions", "threadpoolctl", "hmmlearn.hmm",
    "numba", "PIL.Image",
)

_PR_SET_PDEATHSIG = 1
# Set per launch by jupyter_client and by pytest (the test that starts the kernel); no preloaded module
# reads them when imported, and the kernel gets them as asked. (JPY_PARENT_PID is read at import, by
# ipykernel.kernelapp: the zygote sets it as jupyter_client does, to the pytest worker's pid.)
_PER_LAUNCH = ("JPY_SESSION_NAME", "PYTEST_CURRENT_TEST")
# What ipykernel sets, where MPLBACKEND is not set, before a kernel's first cell (IPKernelApp.init_gui_pylab).
_INLINE = "module://matplotlib_inline.backend_inline"


def _comparable(env):
    return {k: v for k, v in env.items() if not k.startswith(_PER_LAUNCH)}


def _die_with_parent(parent):
    """Ask Linux to SIGKILL this process when its parent exits; False when that is not possible."""
    import ctypes
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    return os.getppid() == parent   # the parent may have exited before the call


# ---- the zygote (runs as ``python tools/kernel_fork.py``) ------------------------------------------------

def _threads():
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return 0


def _run_kernel(request, ready_w, set_by_imports, zygote):
    """In the forked child: become what ``Popen(argv, start_new_session=True, env=..., cwd=...)`` makes,
    then run ``-m ipykernel_launcher`` as Python's ``-m`` does, and exit with its status."""
    import runpy
    signal.signal(signal.SIGINT, signal.default_int_handler)   # as in a new process
    os.setsid()
    if not _die_with_parent(zygote):
        raise SystemExit(70)   # before "ok": the zygote reaps it and the launch falls back
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    os.close(devnull)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    os.environ.update(set_by_imports)   # as a new kernel importing those modules would have them
    if "numpy" in sys.modules:   # (``random`` is reseeded in a forked child by Python itself)
        sys.modules["numpy"].random.seed()   # fresh entropy, as numpy's import draws for a new process
    module = request["argv"][2]
    sys.argv = [module] + request["argv"][3:]
    sys.path[0] = os.getcwd()   # what ``python -m`` puts first
    os.write(ready_w, b"ok")
    os.close(ready_w)
    code = 0
    try:
        runpy.run_module(module, run_name="__main__", alter_sys=True)
    except SystemExit as exc:
        code = exc.code
    # Leave as the interpreter would: SystemExit raised here unwinds to the top and exits normally
    # (atexit handlers, flushing, joining threads), never back into the zygote's loop.
    raise SystemExit(code)


def _import_pandas():
    """Import pandas as a kernel does: pandas sets two display options at import from what it finds.
    ``display.max_columns`` is 0 in a terminal (the table as wide as the terminal) and 20 in a kernel,
    which it tells from ``get_ipython()`` having a ``kernel``; preloaded without this, the notebooks'
    tables were printed as in a terminal and nbval failed 7 cells. ``display.encoding`` is
    ``sys.stdout.encoding``, in a kernel ipykernel's ``OutStream.encoding``."""
    import builtins
    import io
    from ipykernel.iostream import OutStream
    stdout = sys.stdout
    builtins.get_ipython = lambda: _KernelShell
    sys.stdout = io.TextIOWrapper(io.BytesIO(), encoding=OutStream.encoding)
    try:
        import pandas  # noqa: F401
    finally:
        sys.stdout = stdout
        del builtins.get_ipython


class _KernelShell:
    kernel = None


def _serve():
    parent = os.getppid()
    if not _die_with_parent(parent) and os.getppid() != parent:
        return
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C reaches the worker's group; the worker ends us
    # Replies go to a copy of the pipe to the worker; what anything writes to standard output goes to
    # standard error.
    replies = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    os.environ["JPY_PARENT_PID"] = str(parent)
    before = dict(os.environ)
    env = _comparable(before)
    if not os.environ.get("MPLBACKEND"):
        os.environ["MPLBACKEND"] = _INLINE   # (so in set_by_imports: each kernel is given it, as ipykernel would)
    for name in PRELOAD:
        try:
            _import_pandas() if name == "pandas" else __import__(name)
        except ImportError:
            pass
    # numba builds its typing and target contexts and LLVM's code generator at the first compilation in a
    # process (about 0.5 s, paid by every kernel's first call of a cached vlmm function), whatever it
    # compiles; a function of no consequence does it here. Each compilation refreshes them, so what
    # a kernel compiles or loads later is as in a new process.
    try:
        import numba
        numba.njit(lambda x: x + 1)(1)
    except ImportError:
        pass
    # (scikit-learn sets KMP_DUPLICATE_LIB_OK and KMP_INIT_AT_FORK when imported)
    set_by_imports = {k: v for k, v in os.environ.items() if before.get(k) != v}
    requests = sys.stdin.buffer
    children = set()
    for line in requests:
        request = json.loads(line)
        reply = {}
        if request["op"] == "fork":
            differ = sorted(k for k in set(env) | set(_comparable(request["env"]))
                            if env.get(k) != request["env"].get(k))
            if differ:
                reply = {"pid": None, "why": f"environment differs in {differ}"}
            elif _threads() != 1:
                reply = {"pid": None, "why": "threads"}
            else:
                reply = _fork(request, set_by_imports, children, replies)
        elif request["op"] == "poll":
            pid = request["pid"]
            done, status = os.waitpid(pid, os.WNOHANG) if pid in children else (pid, 0)
            reply = {"returncode": os.waitstatus_to_exitcode(status) if done else None}
            if done:
                children.discard(pid)
        replies.write(json.dumps(reply).encode() + b"\n")
        replies.flush()


def _fork(request, set_by_imports, children, replies):
    zygote = os.getpid()
    try:
        ready_r, ready_w = os.pipe()
    except OSError as exc:
        return {"pid": None, "why": f"os.pipe: {exc}"}
    replies.flush()
    try:
        pid = os.fork()
    except OSError as exc:
        os.close(ready_r)
        os.close(ready_w)
        return {"pid": None, "why": f"os.fork: {exc}"}
    if pid == 0:
        os.close(ready_r)
        replies.close()   # (flushed above) the worker's pipe is the zygote's alone
        _run_kernel(request, ready_w, set_by_imports, zygote)
    os.close(ready_w)
    ok = os.read(ready_r, 2) == b"ok"
    os.close(ready_r)
    if not ok:
        os.waitpid(pid, 0)
        return {"pid": None, "why": "the child could not set itself up"}
    children.add(pid)
    return {"pid": pid}


# ---- in the pytest worker ------------------------------------------------------------------------------

class Zygote:
    """The worker's end of a zygote: ``argv`` (this file, run by this Python) started in the current
    environment and directory, asked one JSON line at a time."""

    def __init__(self, argv=None):
        argv = [sys.executable, os.path.abspath(__file__)] if argv is None else list(argv)
        self.process = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        env=os.environ.copy(), cwd=os.getcwd())
        self._lock = threading.Lock()   # one request and its reply at a time

    def ask(self, timeout=120, **request):
        """Send one request and read its reply; OSError (and the zygote killed) if none comes in time
        or it cannot be read, so that a stuck zygote costs a fallback to new kernels, never a hung
        ``make test``."""
        import select
        with self._lock:
            try:
                self.process.stdin.write(json.dumps(request).encode() + b"\n")
                self.process.stdin.flush()
            except BrokenPipeError as exc:
                raise OSError("the kernel zygote exited") from exc
            if not select.select([self.process.stdout], [], [], timeout)[0]:
                self.process.kill()
                raise OSError(f"the kernel zygote did not answer in {timeout} s")
            line = self.process.stdout.readline()
            if not line:
                raise OSError("the kernel zygote exited")
            try:
                reply = json.loads(line)
            except ValueError:
                self.process.kill()
                raise OSError(f"the kernel zygote's reply was not understood: {line[:200]!r}") from None
            return reply

    def close(self):
        try:
            self.process.stdin.close()   # the zygote's cue to exit
        except BrokenPipeError:
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.process.stdout.close()


class ForkedKernel:
    """The part of ``subprocess.Popen`` that jupyter_client's ``LocalProvisioner`` uses, for a kernel
    forked by the zygote (its parent, which reaps it and reports its exit status)."""

    stdin = stdout = stderr = None

    def __init__(self, zygote, pid):
        self._zygote, self.pid, self.returncode = zygote, pid, None

    def poll(self):
        if self.returncode is None:
            try:
                self.returncode = self._zygote.ask(op="poll", pid=self.pid)["returncode"]
            except OSError:   # the zygote is gone, and its kernels with it
                self.returncode = -9
        return self.returncode

    def wait(self, timeout=None):
        end = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if end is not None and time.monotonic() > end:
                raise subprocess.TimeoutExpired(["ipykernel_launcher"], timeout)
            time.sleep(0.02)
        return self.returncode

    def send_signal(self, signum):
        if self.poll() is None:   # not yet reaped, so the pid is still this kernel's
            os.kill(self.pid, signum)

    def terminate(self):
        self.send_signal(signal.SIGTERM)

    def kill(self):
        self.send_signal(signal.SIGKILL)


_zygote = None
fallbacks = []   # why a launch was not forked (for tests and for a look when make test is slow)


@contextlib.contextmanager
def own_zygote():
    """Within this block, forked kernels come from a zygote of their own, started (at the first launch) in
    the environment of that moment, and closed at the end; the worker's zygote is left as it was."""
    global _zygote
    saved, _zygote = _zygote, None
    try:
        yield
    finally:
        if _zygote is not None:
            _zygote.close()
        _zygote = saved


def _to_devnull(stream):
    return stream == subprocess.DEVNULL or getattr(stream, "name", None) == os.devnull


def forking_launch_kernel(original):
    def launch_kernel(cmd, stdin=None, stdout=None, stderr=None, env=None, independent=False, cwd=None,
                      **kw):
        global _zygote
        forkable = (not independent and not kw and env is not None and len(cmd) >= 3
                    and cmd[0] == sys.executable and cmd[1:3] == ["-m", "ipykernel_launcher"]
                    and stdin is None and stdout is None and _to_devnull(stderr))
        if forkable and env.get("PYTHONHASHSEED", "random") == "random":
            fallbacks.append("PYTHONHASHSEED is not set")
        elif forkable:
            try:
                if _zygote is None:
                    _zygote = Zygote()
                env = dict(env)
                env["JPY_PARENT_PID"] = str(os.getpid())
                reply = _zygote.ask(op="fork", argv=list(cmd), env=env,
                                    cwd=os.fspath(cwd) if cwd is not None else os.getcwd())
            except OSError as exc:
                reply = {"pid": None, "why": str(exc)}
            pid = reply["pid"]
            if pid is None:
                fallbacks.append(reply["why"])
            else:
                return ForkedKernel(_zygote, pid)
        return original(cmd, stdin=stdin, stdout=stdout, stderr=stderr, env=env, independent=independent,
                        cwd=cwd, **kw)
    return launch_kernel


def pytest_configure(config):
    if os.environ.get("VLMM_FORK_KERNELS", "1") == "0" or not sys.platform.startswith("linux"):
        return
    try:
        from jupyter_client.provisioning import local_provisioner
    except ImportError:
        return
    local_provisioner.launch_kernel = forking_launch_kernel(local_provisioner.launch_kernel)


def pytest_unconfigure(config):
    global _zygote
    if _zygote is not None:
        _zygote.close()
        _zygote = None


if __name__ == "__main__":
    _serve()
