"""The check of a ``--scheduler`` address: a dask scheduler answers there, within seconds.

:func:`check_scheduler` runs before a store is created. For ``tcp://`` (and ``ws://``,
``ucx://`` where installed) it performs dask's own handshake (:func:`distributed.comm.connect`:
both ends send their handshake, then read the other's) and asks the peer's ``identity``,
all under one deadline: a port that accepts and says nothing, or speaks another protocol
(an HTTP server, the dashboard's port), or a dask worker, is refused in one line. For
``tls://`` and ``wss://``, whose handshake needs the cluster's certificates, only that
the port accepts connections is checked. ``inproc://`` addresses exist inside one
process only and are refused.
"""

from __future__ import annotations

import asyncio
import importlib.util
import socket

__all__ = ["SchedulerAddressError", "check_scheduler"]

#: Transports whose handshake needs no credentials: checked with dask's handshake.
_HANDSHAKE = ("tcp", "ws", "ucx")
#: The modules a transport needs beyond distributed (UCX's bindings, either of them).
_MODULES = {"ucx": ("ucp", "distributed_ucxx")}


class SchedulerAddressError(ValueError):
    """No dask scheduler answers at the address (one line)."""


def _parse(address: str) -> tuple[str, str | None, int | None]:
    """``(scheme, host, port)`` of a scheduler address; ValueError if it is none."""
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    scheme, location = parse_address(address)
    get_backend(scheme)  # ValueError for an unknown scheme
    if scheme == "inproc":
        return scheme, None, None
    host, port = parse_host_port(location)
    return scheme, host, port


def _installed(scheme: str) -> bool:
    modules = _MODULES.get(scheme, ())
    return not modules or any(importlib.util.find_spec(m) is not None for m in modules)


async def _identity(address: str, timeout: float) -> dict:
    """dask's handshake with ``address``, then its ``identity`` (a dict), within ``timeout``."""
    from distributed.comm import connect  # imported by _handshake, before the clock starts

    comm = await connect(address, timeout=timeout)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def _handshake(address: str, timeout: float) -> str | None:
    """Why ``address`` is no dask scheduler, or None if it is one."""
    import distributed.comm  # noqa: F401 (seconds on a loaded host: not the peer's time)

    try:
        reply = asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout))
    except TimeoutError:
        return f"it accepts connections but sent no dask handshake within {timeout:g} s"
    except MemoryError:  # the reply's first 8 bytes read as a length: text, not dask frames
        return "it answers in another protocol than dask's (an HTTP server, a dashboard?)"
    except Exception as exc:  # closed, garbled: anything but a scheduler's reply
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return f"it does not speak dask's protocol ({type(exc).__name__}: {reason[:120]})"
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        return f"a dask {kind or 'peer'} answers there, not a scheduler"
    return None


def check_scheduler(address: str, timeout: float = 5.0) -> None:
    """Check that a dask scheduler answers at ``address`` within ``timeout`` seconds.

    Parameters
    ----------
    address : str
        A scheduler address, e.g. ``tcp://10.0.0.5:8786``.
    timeout : float
        Deadline of the connection and of the handshake (s).

    Raises
    ------
    SchedulerAddressError
        One line: the address is malformed, its transport is not installed or lives in
        one process (``inproc``), nothing accepts connections there, or what answers
        is not a dask scheduler.
    """
    try:
        scheme, host, port = _parse(address)
    except ValueError as exc:
        raise SchedulerAddressError(
            f"{address!r} is not a scheduler address, e.g. tcp://10.0.0.5:8786 ({exc})"
        ) from None
    if scheme == "inproc":
        raise SchedulerAddressError(
            f"{address}: inproc:// addresses exist inside one process only; give the "
            "scheduler's tcp:// address, e.g. tcp://10.0.0.5:8786"
        )
    if not _installed(scheme):
        raise SchedulerAddressError(
            f"{address}: the {scheme}:// transport is not installed "
            f"(it needs {' or '.join(_MODULES[scheme])}); use the scheduler's tcp:// address"
        )
    _reach(address, host, port, timeout)  # a closed port fails at once, not after retries
    if scheme not in _HANDSHAKE:  # tls, wss: the handshake needs the cluster's certificates
        return
    why = _handshake(address, timeout)
    if why is not None:
        raise SchedulerAddressError(
            f"{address}: {why}; is it a dask scheduler's address (port 8786 by default, "
            "not the dashboard's 8787)?"
        )


def _reach(address: str, host: str | None, port: int | None, timeout: float) -> None:
    try:
        socket.create_connection((host or "127.0.0.1", port), timeout=timeout).close()
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise SchedulerAddressError(
            f"cannot reach {address} ({reason}); is the scheduler running?"
        ) from None
