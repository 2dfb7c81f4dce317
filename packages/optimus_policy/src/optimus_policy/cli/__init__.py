"""The package's commands, each a thin layer over a library call: parse the flags, build
the typed config, call the function, print.

- ``optimus-train`` (:mod:`.train`): :func:`optimus_policy.train.train`;
- ``optimus-eval`` (:mod:`.evaluate`): :func:`optimus_policy.evaluation.evaluate`;
- ``optimus-select`` (:mod:`.select`): :func:`optimus_policy.selection.select`;
- ``optimus-average`` (:mod:`.average`): :func:`optimus_policy.averaging.average`.

The root ``optimus`` command (``optimus_cli``) mounts the same parsers as subcommands.
"""
