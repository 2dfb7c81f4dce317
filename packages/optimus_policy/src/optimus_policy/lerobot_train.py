"""``lerobot-train`` itself, with the data-loading backport of lerobot 0.6.x applied.

    python -m optimus_policy.lerobot_train --policy.discover_packages_path=optimus_policy \\
        --policy.type=optimus_transformer_gmm --dataset.root=... [any lerobot-train flag]

It takes exactly ``lerobot-train``'s flags and runs LeRobot's own ``main``; the only
difference is :func:`~optimus_policy.lerobot_backports.use_column_view_delta_queries`,
which reads the windowed frames faster per sample and returns the same data
(``benchmarks/train_throughput.py`` times both readers).
``optimus-train`` runs this module; plain ``lerobot-train`` works too, at the stock speed.
"""

from __future__ import annotations

from lerobot.scripts import lerobot_train

from optimus_policy.lerobot_backports import use_column_view_delta_queries


def main() -> None:
    use_column_view_delta_queries()
    lerobot_train.main()


if __name__ == "__main__":
    main()
