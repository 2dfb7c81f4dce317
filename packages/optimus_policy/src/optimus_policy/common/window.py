"""The observation window a policy sees during a rollout.

At the start of an episode the window is filled with copies of the first observation, as
in training (LeRobot pads episode starts by repeating the first frame) and as robomimic
seeds its rollouts.
"""

from __future__ import annotations

from collections import deque

import torch


class FrameWindow:
    """The last ``length`` items (tensors, or dicts of tensors) pushed, stacked on dim 1."""

    def __init__(self, length: int) -> None:
        self.length = length
        self._items: deque = deque(maxlen=length)

    def clear(self) -> None:
        self._items.clear()

    def push(self, item) -> None:
        if not self._items:
            self._items.extend([item] * self.length)
        else:
            self._items.append(item)

    def stacked(self):
        first = self._items[0]
        if isinstance(first, dict):
            return {key: torch.stack([item[key] for item in self._items], dim=1) for key in first}
        return torch.stack(list(self._items), dim=1)
