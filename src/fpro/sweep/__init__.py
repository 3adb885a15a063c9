"""``fpro sweep``: hyper-parameter studies over any PPOConfig / EnvConfig field (Optuna).

Modules: ``config`` (the sweep file, checked against the training models), ``study`` (the
Optuna study: objective, trials in-process or as Ray tasks, best config, plots).
docs/scale-out.md has the command lines. Optuna is the ``sweep`` extra.
"""
