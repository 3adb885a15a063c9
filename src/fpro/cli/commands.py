"""Registry of the CLI command groups; each group is one module of ``fpro.cli``."""

from __future__ import annotations

import importlib

import typer

#: (module, attribute, kind, name): kind "group" adds a sub-app, "command" one command.
_COMMANDS: tuple[tuple[str, str, str, str], ...] = (
    ("fpro.cli.path", "app", "group", "path"),
    ("fpro.cli.machine", "machine", "command", "machine"),
    ("fpro.cli.export", "export", "command", "export"),
    ("fpro.cli.scene", "app", "group", "scene"),
    ("fpro.cli.scan", "app", "group", "scan"),
    ("fpro.cli.validate", "validate", "command", "validate"),
    ("fpro.cli.train", "train", "command", "train"),
    ("fpro.cli.route", "route", "command", "route"),
    ("fpro.cli.bench", "app", "group", "bench"),
    ("fpro.cli.sweep", "sweep", "command", "sweep"),
    ("fpro.cli.demo", "demo", "command", "demo"),
)


def register(app: typer.Typer) -> None:
    """Attach every command group to ``app``."""
    for module_name, attr, kind, name in _COMMANDS:
        target = getattr(importlib.import_module(module_name), attr)
        if kind == "group":
            app.add_typer(target, name=name)
        else:
            app.command(name)(target)
