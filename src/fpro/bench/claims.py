"""Run claims: a bench run is done by one process, however many share the store.

A claim is the file ``runs/<method>/<pipe>/seed<k>.claim`` (beside the run folder), created
with ``O_CREAT | O_EXCL`` so exactly one creator wins on any POSIX file system, holding the
claimant's host, pid, time and a random token. A claim of a process on this host that no
longer exists (killed) is stale and taken over; a claim from another host is honoured
until its owner releases it or a person deletes the file (docs/scale-out.md). Taking over
goes through a second exclusive file named after the stale token, so two processes that
both saw the stale claim cannot both replace it.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fpro.errors import FproError

SUFFIX = ".claim"


@dataclass(frozen=True)
class Claim:
    """A claim this process holds: the file and the token written in it."""

    file: Path
    token: str


def claim_file(run_folder: Path) -> Path:
    """The claim file of a run folder (``.../seed<k>`` -> ``.../seed<k>.claim``)."""
    run_folder = Path(run_folder)
    return run_folder.with_name(run_folder.name + SUFFIX)


def _create(file: Path, token: str) -> bool:
    """Create ``file`` exclusively with this process's identity; False if it exists."""
    try:
        fd = os.open(file, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        return False
    doc = {"host": socket.gethostname(), "pid": os.getpid(), "time": time.time(),
           "token": token}  # fmt: skip
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        json.dump(doc, handle)
        handle.flush()
        os.fsync(handle.fileno())
    return True


def read_claim(file: Path) -> dict[str, Any] | None:
    """The claim's content; None if the file is gone. A claim being written (empty or
    partial) reads as ``{}``: held by someone unknown, never stale."""
    try:
        text = Path(file).read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError:
        return {}
    return doc if isinstance(doc, dict) else {}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by another user
        return True
    return True


def is_stale(holder: dict[str, Any]) -> bool:
    """Whether a claim's owner is known dead: this host, and its pid runs no more."""
    pid = holder.get("pid")
    return (holder.get("host") == socket.gethostname() and isinstance(pid, int)
            and "token" in holder and not _alive(pid))  # fmt: skip


def _take_over(file: Path, holder: dict[str, Any]) -> bool:
    """Remove the stale claim ``holder`` if this process wins the right to."""
    lock = file.with_name(f"{file.name}.takeover-{holder['token']}")
    if not _create(lock, uuid.uuid4().hex):
        return False
    try:
        current = read_claim(file)
        if current is None or current.get("token") != holder["token"]:
            return False  # replaced or released meanwhile
        file.unlink()
        return True
    finally:
        lock.unlink(missing_ok=True)


def try_claim(run_folder: Path) -> Claim | None:
    """Claim a run for this process; None when another live process holds it."""
    file = claim_file(run_folder)
    file.parent.mkdir(parents=True, exist_ok=True)
    token = uuid.uuid4().hex
    for _ in range(3):
        if _create(file, token):
            return Claim(file, token)
        holder = read_claim(file)
        if holder is None:
            continue  # released between our attempt and the read: try again
        if not is_stale(holder) or not _take_over(file, holder):
            return None
    return None


def release(claim: Claim) -> None:
    """Remove the claim if it is still ours (a taken-over claim is left alone)."""
    holder = read_claim(claim.file)
    if holder is not None and holder.get("token") == claim.token:
        with contextlib.suppress(FileNotFoundError):
            claim.file.unlink()


def describe(file: Path) -> str:
    """'host pid N since HH:MM:SS' for a message naming who holds a run."""
    holder = read_claim(file) or {}
    since = holder.get("time")
    when = time.strftime("%H:%M:%S", time.localtime(since)) if isinstance(since, float) else "?"
    return f"{holder.get('host', '?')} pid {holder.get('pid', '?')} since {when}"


@contextlib.contextmanager
def held(target: Path, poll_s: float = 0.05, timeout_s: float = 600.0) -> Iterator[Claim]:
    """Hold the claim on ``target`` for the block, waiting for it while another live process
    has it (one writer of a store's tables at a time); FproError after ``timeout_s`` (a
    holder on another host that died is never stale by itself)."""
    deadline = time.monotonic() + timeout_s
    while (claim := try_claim(target)) is None:
        if time.monotonic() > deadline:
            file = claim_file(target)
            raise FproError(f"{file}: held by {describe(file)} for over {timeout_s:.0f} s; "
                            "delete the file if that process is gone")
        time.sleep(poll_s)
    try:
        yield claim
    finally:
        release(claim)
