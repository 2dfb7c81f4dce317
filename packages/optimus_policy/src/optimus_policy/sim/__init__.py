"""The simulator boundary: the only part of ``optimus_policy`` that imports ``optimus_envs``.

Rollouts (``optimus-eval``, ``optimus-select``) need the Optimus simulator, which the
``sim`` extra installs (``pip install 'optimus-policy[sim]'``); training, the models and
the checkpoint tools do not, and never import this subpackage. Importing it without
``optimus-envs`` raises :class:`~optimus_policy.errors.SimulatorNotInstalledError`, which
names that fix.

- :mod:`~optimus_policy.sim.envs`: the dataset's env, its episode limit, episode videos;
- :mod:`~optimus_policy.sim.episodes`: a policy's episode on ``optimus_envs.episode``'s
  runner, with the failure analysis (:class:`~optimus_policy.sim.episodes.FailureAnalysis`)
  that every agent's episode shares;
- :mod:`~optimus_policy.sim.runners`: the policy runner the rollout workers build.
"""

from __future__ import annotations

from optimus_policy.errors import SimulatorNotInstalledError

try:
    import optimus_envs  # noqa: F401
except ImportError as error:
    if (error.name or "").partition(".")[0] != "optimus_envs":
        raise  # installed but broken: the original error says why
    raise SimulatorNotInstalledError(
        "Rollouts need the Optimus simulator, which is not installed: "
        "pip install 'optimus-policy[sim]'."
    ) from error
