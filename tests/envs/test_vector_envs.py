"""Camera envs in Gymnasium's async vector env, under every multiprocessing start method.

LeRobot's own evaluation steps async vector envs. A GL context made in the parent before
the fork deadlocked every worker in MuJoCo's renderer set-up, so the env makes its
renderers lazily, in the process that renders. Each case runs in a subprocess with a
timeout, so that a regression fails instead of hanging the suite.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

_SCRIPT = textwrap.dedent(
    """
    import sys
    import gymnasium as gym
    import numpy as np
    import optimus_envs

    context = sys.argv[1]
    vector = gym.make_vec(
        "Optimus/Stack-v0", num_envs=2, vectorization_mode="async",
        vector_kwargs={"context": context},
    )
    observation, _ = vector.reset(seed=[3, 4])
    for _ in range(2):
        observation, *_ = vector.step(np.zeros((2, 7), np.float32))
    vector.close()
    single = optimus_envs.make("Optimus/Stack-v0")
    single.reset(seed=3)
    for _ in range(2):
        expected, *_ = single.step(np.zeros(7, np.float32))
    for camera, images in observation["pixels"].items():
        assert images.shape[0] == 2 and images.dtype == np.uint8, camera
        assert np.array_equal(images[0], expected["pixels"][camera]), camera
        assert images[0].std() > 0, camera
    print("ok")
    """
)


@pytest.mark.parametrize("context", ["fork", "forkserver", "spawn"])
def test_async_vector_envs_with_cameras_render_under_every_start_method(context):
    environment = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    result = subprocess.run(
        [sys.executable, "-c", _SCRIPT, context],
        capture_output=True,
        text=True,
        timeout=300,
        env=environment | {"HF_HUB_OFFLINE": "1"},
    )
    assert result.returncode == 0 and result.stdout.strip().endswith("ok"), result.stderr
