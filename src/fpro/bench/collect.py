"""``fpro bench collect``: stores from several machines merged into one, tables rebuilt.

Every finished run of every source store is copied into the target whole (copied beside
its place, then renamed in; its claim held meanwhile), unless the target has that run
already. All runs must share one scene and one budget. The target's results.csv,
tables.md, figures and report.html are then rebuilt from everything it holds, so the
merge of partial stores gives the tables one full run would (docs/scale-out.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from fpro.bench.claims import release, try_claim
from fpro.bench.runner import write_store_outputs
from fpro.bench.store import (
    RESULT_FILE,
    Key,
    check_identity,
    install_run,
    read_document,
    run_dir,
    store_identity,
    stored_runs,
)
from fpro.errors import FproError, InputError
from fpro.scene import Scene, load_scene


@dataclass
class CollectOutcome:
    """What a merge did: runs copied in, runs the target had already, files written."""

    copied: list[Key] = field(default_factory=list)
    present: list[Key] = field(default_factory=list)
    busy: list[Key] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)


def _scene_of(stores: Sequence[Path], scene: str | None) -> tuple[Scene, int]:
    """The one scene and budget of the stores' results (``scene`` names it when the stored
    name is not a built-in or the file moved)."""
    identities = [(s, store_identity(s)) for s in stores]
    found = [(s, ident) for s, ident in identities if ident is not None]
    if not found:
        raise InputError("no finished runs in these stores", field="DIR",
                         value=", ".join(map(str, stores)))  # fmt: skip
    store, (name, digest, budget) = found[0]
    try:
        obj = load_scene(scene or name)
    except FproError as exc:
        raise InputError(f"cannot load the stores' scene ({exc}); give --scene",
                         field="--scene", value=scene or name) from None  # fmt: skip
    if obj.digest != digest:
        raise InputError(f"is not the scene the runs in {store} were made on (digest differs)",
                         field="--scene", value=scene or name)  # fmt: skip
    return obj, budget


def collect(stores: Sequence[Path], out: Path, scene: str | None = None) -> CollectOutcome:
    """Merge ``stores`` into ``out`` and rebuild its outputs."""
    stores = [Path(s) for s in stores]
    for s in stores:
        if not s.is_dir():
            raise InputError("is not a folder", field="DIR", value=str(s))
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder", field="--out", value=str(out))
    obj, budget = _scene_of([*stores, out] if out.is_dir() else stores, scene)
    sources = [(key, file) for s in stores for key, file in stored_runs(s)]
    for _, file in sources:  # all checked before anything is copied
        check_identity(read_document(file), file, obj.digest, budget, obj.name)
    outcome = CollectOutcome()
    for key, file in sources:
        final = run_dir(out, *key)
        if final.resolve() == file.parent.resolve() or (final / RESULT_FILE).is_file():
            outcome.present.append(key)
            continue
        claim = try_claim(final)
        if claim is None:
            outcome.busy.append(key)
            continue
        try:
            if install_run(final, source=file.parent):
                outcome.copied.append(key)
            else:
                outcome.present.append(key)
        finally:
            release(claim)
    outcome.files = write_store_outputs(out, obj, budget)
    return outcome
