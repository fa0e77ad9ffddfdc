"""A throw-away single-node Ray cluster on 127.0.0.1 for the tests, stopped even on failure.

`ray start --head` runs in a process group of its own, and stopping the cluster signals that
group and its descendants (Ray's workers) by process id only: `ray stop` would stop every Ray
process of the user on the machine, other people's clusters included.
"""

from __future__ import annotations

import ipaddress
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

START_TIMEOUT_SECONDS = 120
"""How long `ray start --head` may take. It takes about 6 s on this 2-core machine; 120 s
only trips on a hang, and then the test fails instead of waiting forever."""

STOP_GRACE_SECONDS = 1
"""How long the cluster gets to exit after SIGTERM before SIGKILL. Ray's gcs_server, raylet
and autoscaler monitor outlive SIGTERM by 30 s and more here, so a longer grace only loses
time; nothing of the cluster is kept after the test."""

STOP_TIMEOUT_SECONDS = 10
"""How long the killed processes may take to disappear; they go within a second."""

OBJECT_STORE_BYTES = 100_000_000
"""The object store's size. A sweep job ships a config and a few rows (kilobytes); without
a limit Ray sizes the store at 30 % of the machine's memory."""


@dataclass(frozen=True)
class RayCluster:
    """A running local cluster: its address and the environment a driver needs to join it."""

    address: str
    driver_env: dict[str, str]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _ray_command() -> list[str]:
    script = Path(sys.executable).parent / "ray"
    if script.exists():
        return [str(script)]
    found = shutil.which("ray")
    if found is None:
        raise RuntimeError("the ray command is not installed next to this Python "
                           "(pip install -e '.[ray]' installs it)")
    return [found]


def _cluster_env() -> dict[str, str]:
    """The variables that keep the cluster on 127.0.0.1 and let a driver join it."""
    return {
        # Otherwise Ray replaces 127.0.0.1 by the machine's outward address and binds there
        # (ray._private.services.resolve_ip_for_localhost); 0 keeps the single-node setup.
        "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
        # Ray turns token authentication on by default and refuses to start without a token.
        "RAY_AUTH_TOKEN": secrets.token_hex(32),
        # Fixed by default (44227, 44217): two clusters on one machine would collide.
        "DASHBOARD_METRIC_PORT": str(free_port()),
        "AUTOSCALER_METRIC_PORT": str(free_port()),
        "RAY_USAGE_STATS_ENABLED": "0",
    }


def _process_table() -> dict[int, tuple[int, int]]:
    """Every live process as pid -> (parent pid, process group), read from /proc."""
    table = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue  # gone meanwhile
        state, parent, group = stat[stat.rindex(")") + 2:].split()[:3]
        if state != "Z":  # a zombie has exited already
            table[int(entry.name)] = (int(parent), int(group))
    return table


def _cluster_processes(group: int) -> set[int]:
    """The processes of ``group`` and their descendants: Ray's workers leave the group."""
    table = _process_table()
    found = {pid for pid, (_, pgid) in table.items() if pgid == group}
    grew = True
    while grew:
        children = {pid for pid, (parent, _) in table.items() if parent in found}
        grew = not children <= found
        found |= children
    return found


def _listening_addresses(pids: set[int]) -> set[str]:
    """The local addresses that ``pids`` listen on for TCP, from /proc/net/tcp{,6}."""
    inodes = set()
    for pid in pids:
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue  # gone meanwhile
        for fd in fds:
            try:
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue  # closed meanwhile
            if link.startswith("socket:["):
                inodes.add(link[len("socket:["):-1])
    found = set()
    for table in ("tcp", "tcp6"):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                raw = bytes.fromhex(fields[1].split(":")[0])
                # the kernel prints each 32-bit word of the address in host (little) order
                ordered = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
                found.add(str(ipaddress.ip_address(ordered)))
    return found


def _is_loopback(address: str) -> bool:
    ip = ipaddress.ip_address(address)
    mapped = getattr(ip, "ipv4_mapped", None)
    return ip.is_loopback or (mapped is not None and mapped.is_loopback)


def _stop_cluster(group: int) -> None:
    """SIGTERM the cluster's processes, SIGKILL what is left after the grace period."""
    targets = _cluster_processes(group)
    for sig, wait in ((signal.SIGTERM, STOP_GRACE_SECONDS),
                      (signal.SIGKILL, STOP_TIMEOUT_SECONDS)):
        targets = (targets | _cluster_processes(group)) & set(_process_table())
        for pid in targets:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        while targets and time.monotonic() < deadline:
            time.sleep(0.2)
            targets &= set(_process_table())
        if not targets:
            return
    raise RuntimeError(f"processes {sorted(targets)} of the Ray cluster survived SIGKILL")


@contextmanager
def local_ray_cluster(num_cpus: int = 2) -> Iterator[RayCluster]:
    """Start a head node on 127.0.0.1 with ``num_cpus`` workers; stop it on leaving."""
    port = free_port()
    env = _cluster_env()
    # Ray's socket paths must stay under 108 characters: pytest's tmp_path is too deep.
    temp_dir = tempfile.mkdtemp(prefix="gutlab-ray-")
    command = [*_ray_command(), "start", "--head", "--node-ip-address=127.0.0.1",
               f"--port={port}", f"--num-cpus={num_cpus}", "--include-dashboard=false",
               "--disable-usage-stats", f"--temp-dir={temp_dir}",
               f"--object-store-memory={OBJECT_STORE_BYTES}",
               f"--ray-client-server-port={free_port()}",
               f"--dashboard-agent-listen-port={free_port()}"]
    starter = subprocess.Popen(command, env={**os.environ, **env}, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        try:
            output, _ = starter.communicate(timeout=START_TIMEOUT_SECONDS)
        except subprocess.TimeoutExpired as error:
            raise RuntimeError(f"`ray start` did not finish in {START_TIMEOUT_SECONDS} s"
                               ) from error
        if starter.returncode != 0:
            raise RuntimeError(f"`ray start` failed (exit {starter.returncode}):\n{output}")
        outward = {a for a in _listening_addresses(_cluster_processes(starter.pid))
                   if not _is_loopback(a)}
        if outward:
            raise RuntimeError(f"the Ray cluster listens beyond 127.0.0.1: {sorted(outward)}")
        yield RayCluster(address=f"127.0.0.1:{port}", driver_env=env)
    finally:
        if starter.poll() is None:  # a hung `ray start`: reap it so its group can empty
            starter.kill()
            starter.wait(timeout=STOP_TIMEOUT_SECONDS)
        try:
            _stop_cluster(starter.pid)
        finally:
            shutil.rmtree(temp_dir, ignore_errors=True)
