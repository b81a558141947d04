"""Starting and stopping the rig's nodes as processes, through the launchers ``ros2 run`` uses.

Used by the campaign runner, ``./rig analyze``, the benchmarks and the graph tests, so that all of them run the
nodes exactly as a user does.
"""
from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

from mb_rig_common.qos import with_dds_profiles


def executable(package: str, name: str) -> Path:
    """The installed launcher of ``ros2 run package name``, found through the ament index."""
    from ament_index_python.packages import get_package_prefix
    return Path(get_package_prefix(package)) / 'lib' / package / name


def ros_args(params: dict | None = None, params_file=None, node_name: str | None = None) -> list[str]:
    """``--ros-args`` for a parameters file, a node name and -p NAME:=VALUE per parameter."""
    args = ['--ros-args']
    if params_file:
        args += ['--params-file', str(params_file)]
    if node_name:
        args += ['-r', f'__node:={node_name}']
    for key, value in (params or {}).items():
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        elif isinstance(value, (list, tuple)):
            value = '[' + ','.join(str(v) for v in value) + ']'
        args += ['-p', f'{key}:={value}']
    return args


def _end_with_parent() -> None:
    """In the child, before exec: SIGTERM when the process that started it dies (Linux ``PR_SET_PDEATHSIG``).

    So a node never outlives a runner killed with SIGKILL (no clean-up of its own runs then); SIGTERM makes each
    node shut down as it does on Ctrl-C (the recorder closes its file). Elsewhere than Linux: nothing.
    """
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass


def launch(package: str, name: str, *args: str, params: dict | None = None, params_file=None,
           node_name: str | None = None, env: dict | None = None, log_path: Path | None = None,
           cwd: Path | None = None) -> subprocess.Popen:
    """Start ``ros2 run package name args --ros-args ...`` in its own process group, output to ``log_path``.

    The process gets SIGTERM if the one that launched it dies first (:func:`_end_with_parent`).
    """
    cmd = [str(executable(package, name)), *args, *ros_args(params, params_file, node_name)]
    out = open(log_path, 'w') if log_path else subprocess.DEVNULL
    return subprocess.Popen(cmd, env=with_dds_profiles(env), stdout=out, stderr=subprocess.STDOUT,
                            start_new_session=True, cwd=cwd, preexec_fn=_end_with_parent)


def _kill(proc: subprocess.Popen) -> None:
    """SIGKILL to the process's group, or to the process alone when it leads none; then reap it.

    A process of :func:`launch` leads its group (a node and its children); one started otherwise (a bench's) does
    not, and ``killpg`` on its pid finds no group.
    """
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        try:
            proc.kill()
        except ProcessLookupError:
            pass
    proc.wait()


def stop(proc: subprocess.Popen, timeout: float = 10.0) -> int:
    """SIGINT, as Ctrl-C would; SIGKILL to the process group if it does not end in time. Returns the exit status."""
    if proc.poll() is None:
        try:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            _kill(proc)
        except ProcessLookupError:
            pass
    return proc.returncode


def stop_all(procs, timeout: float = 10.0) -> list[int]:
    """:func:`stop` for many processes at once: SIGINT to all, then wait for all (SIGKILL past ``timeout``)."""
    import time
    for proc in procs:
        if proc.poll() is None:
            try:
                proc.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + timeout
    for proc in procs:
        try:
            proc.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            _kill(proc)
    return [proc.returncode for proc in procs]
