"""Process control of the mesher: Ctrl-C that stops gmsh at once, gmsh's initialisation, and
the forked copy that meshes one half of a cube beside the parent (its result piped back, its
end tied to the parent's), used by ``conduction/mesh.py``.
"""

import os
import pickle
import signal
import tempfile
import threading
import warnings
from collections.abc import Callable
from contextlib import contextmanager


@contextmanager
def _gmsh_interruptible():
    """Let Ctrl-C end the process at once while gmsh runs.

    gmsh holds the calling thread in C for as long as it meshes, and Python only acts on a
    SIGINT when the call returns (up to minutes later). Inside this block SIGINT has its
    default action, so it ends the process at once, as gmsh's own ``interruptible`` option
    would do for the whole process (SIGTERM too, which the CLI otherwise turns into an
    exception); outside it Ctrl-C raises KeyboardInterrupt as usual
    (atomic writes clean up, the CLI says "interrupted"). Nothing is half-written while gmsh
    runs: the mesh is saved after it returns. Only the main thread can change signal
    handlers; elsewhere (pool and Dask workers) this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    try:
        previous = {s: signal.signal(s, signal.SIG_DFL) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not the main interpreter
        yield
        return
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _init_gmsh(verbose: bool, threads: int) -> None:
    import gmsh

    if not gmsh.isInitialized():
        gmsh.initialize(interruptible=False)  # SIGINT is handled by _gmsh_interruptible
        # gmsh.initialize sets SIGPIPE back to its default, which ends the process silently at
        # a write to a pipe without readers (a CLI command piped into head, a pool's queue to
        # a worker that was ended); Python ignores it and raises BrokenPipeError instead
        if threading.current_thread() is threading.main_thread():
            try:
                signal.signal(signal.SIGPIPE, signal.SIG_IGN)
            except (ValueError, AttributeError):  # not the main interpreter; Windows
                pass
    gmsh.option.setNumber("General.Terminal", 1 if verbose else 0)
    gmsh.option.setNumber("General.NumThreads", threads)
    for dim in (1, 2, 3):  # 0 = General.NumThreads; set them all the same
        gmsh.option.setNumber(f"Mesh.MaxNumThreads{dim}D", threads)


#: :func:`~particlebed.conduction.mesh.build_mesh`'s ``when_a_core_frees`` for the duration of
#: the call
_when_a_core_frees: Callable[[], None] | None = None


def _call_when_ended(fd: int) -> None:
    """In a daemon thread: wait until the write end of the pipe ``fd`` is closed (the forked
    copy that holds it has ended), then close ``fd`` and call :func:`build_mesh`'s
    ``when_a_core_frees``, if any (once)."""
    global _when_a_core_frees
    hook, _when_a_core_frees = _when_a_core_frees, None

    def wait() -> None:
        try:
            while os.read(fd, 1):
                pass
        finally:
            os.close(fd)
        if hook is not None:
            hook()

    try:
        threading.Thread(target=wait, name="particlebed-mesh-copy-ended", daemon=True).start()
    except BaseException:
        os.close(fd)
        raise


def _return_freed_memory() -> None:
    """Hand what gmsh freed back to the operating system. gmsh frees its model in many small
    blocks, which glibc keeps for later small allocations; the solver's arrays are large (taken
    from the system directly), so without this the process held gmsh's peak beside the
    solver's (on a 2 D cube 190 of 448 MB came back). Only where glibc is the C library."""
    import ctypes

    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def _in_two_processes(
    ours: Callable[[Callable[[object], None]], object],
    theirs: Callable[[Callable[[], object]], object],
    processes: int,
) -> tuple[object, object]:
    """``(ours(send), theirs(receive))``, ``theirs`` run in a forked copy of this process and
    its result pickled back through an unlinked file, ``ours`` here. ``ours`` hands one object
    to the copy with ``send(obj)`` (once; if it does not, ``None`` when it returns), which the
    copy's ``receive()`` waits for.

    Both start from the same state (the fork's copy of the gmsh model and of the heap) and do
    the same in the same order either way: with ``processes`` 2 at the same time; with 1 the
    copy waits for ``send`` before it starts and this process waits in ``send`` until the copy
    has ended, so the results are the same for 1 and 2. An error in the copy is raised here as
    RuntimeError with its message: in ``send`` if the copy has ended by then, else when
    ``ours`` returns."""
    # unlinked files: nothing is left behind whichever process ends how
    fds: list[int] = []
    try:
        for _ in range(2):
            fd, path = tempfile.mkstemp(prefix="particlebed-mesh-", suffix=".pickle")
            fds.append(fd)
            os.unlink(path)
        fds += os.pipe()
        fds += os.pipe()  # its write end is open for as long as the copy runs
        with warnings.catch_warnings():
            # Python >= 3.12 warns about fork in a process with threads (BLAS, numba): the
            # copy runs only gmsh on its own model copy and pickle, and ends with os._exit
            warnings.simplefilter("ignore", DeprecationWarning)
            parent = os.getpid()
            pid = os.fork()
    except BaseException:
        for fd in fds:
            os.close(fd)
        raise
    fd, hand, ready, signal_ready, copy_ended, copy_runs = fds
    if pid == 0:  # the copy: do its part, write it, and end without returning to the caller
        try:
            _end_with_parent(parent)
            os.close(signal_ready)
            os.close(copy_ended)
            signalled = False

            def receive() -> object:
                if not signalled and not os.read(ready, 1):
                    raise RuntimeError("the other half ended before it handed over")
                os.lseek(hand, 0, os.SEEK_SET)
                with os.fdopen(os.dup(hand), "rb") as fh:
                    return pickle.load(fh)

            try:
                if processes == 1:  # wait for ``send``; unpickle where the copy asks, as with 2
                    if not os.read(ready, 1):
                        raise RuntimeError("the other half ended before it handed over")
                    signalled = True
                payload = ("result", theirs(receive))
            except BaseException as exc:  # noqa: BLE001 - sent to the parent, which raises it
                payload = ("error", str(exc))
            with os.fdopen(fd, "wb") as fh:
                pickle.dump(payload, fh, protocol=pickle.HIGHEST_PROTOCOL)
        finally:
            os._exit(0)
    # this process keeps its end of ``ready`` open until the copy has ended: a write to a pipe
    # without readers would raise BrokenPipeError here (or end it with SIGPIPE, where gmsh was
    # initialised off the main thread: gmsh.initialize sets SIGPIPE back to its default)
    state: dict = {"sent": False, "waited": False, "theirs": None}

    def wait_for_copy(flags: int = 0) -> bool:
        """Reap the copy (or, with os.WNOHANG, only if it has ended) and read its result."""
        if os.waitpid(pid, flags)[0] != pid:
            return False
        state["waited"] = True
        state["theirs"] = _copy_result(fd)
        return True

    def send(obj: object) -> None:
        if state["sent"]:
            raise RuntimeError("handed over twice")
        state["sent"] = True
        with os.fdopen(os.dup(hand), "wb") as fh:
            pickle.dump(obj, fh, protocol=pickle.HIGHEST_PROTOCOL)
        os.write(signal_ready, b"1")
        if processes == 1:
            wait_for_copy()
        elif wait_for_copy(os.WNOHANG) and state["theirs"][0] == "error":  # ended: stop here
            raise RuntimeError(state["theirs"][1])

    try:
        os.close(copy_runs)
        _call_when_ended(copy_ended)
        result = ours(send)
        if not state["sent"]:
            send(None)
        if not state["waited"]:
            wait_for_copy()
    except BaseException:
        if not state["waited"]:  # this part failed: the copy is not needed
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)
        raise
    finally:
        for f in (ready, signal_ready, hand, fd):
            os.close(f)
    kind, value = state["theirs"]
    if kind == "error":
        raise RuntimeError(value)
    return result, value


def _copy_result(fd: int) -> tuple[str, object]:
    """("result", value) or ("error", message) that the forked copy wrote to ``fd``."""
    os.lseek(fd, 0, os.SEEK_SET)  # the copy wrote through the same open file
    with os.fdopen(os.dup(fd), "rb") as fh:
        try:
            return pickle.load(fh)
        except (EOFError, pickle.UnpicklingError):
            return ("error", "the forked copy that meshed one half ended without a result")


def _end_with_parent(parent: int) -> None:
    """Have the kernel end this (forked) process when ``parent`` ends (Linux; elsewhere the
    copy ends when its half is meshed)."""
    import ctypes

    try:
        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent ended before the call
        os._exit(1)
