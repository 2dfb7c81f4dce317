"""Data generation settings, and the records of them: one kept for resuming, one in the dataset."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from optimus_tamp.datagen.filters import DEFAULT_WORKSPACE, WorkspaceBox
from optimus_tamp.datagen.noise import ActionNoise
from optimus_tamp.errors import DatasetConflictError, InvalidInputError

DEFAULT_PLAN_BUDGET_S = 5.0


@dataclass(frozen=True)
class DatagenConfig:
    env_id: str
    num_demos: int
    out: Path
    seed: int = 0
    workers: int = 1
    control_mode: str = "ee_delta_pose"
    image_size: int = 84
    # None = the task's default cameras; () = no cameras (a state-only dataset).
    camera_names: tuple[str, ...] | None = None
    # None: the env's recommended budget (optimus_envs.recommended_plan_budget), else 5 s.
    plan_budget_s: float | None = None
    stall_steps: int = 5
    plan_shard_size: int = 5
    render_shard_size: int = 20
    max_episodes: int | None = None  # attempts before giving up; default 10x num_demos + 20
    write_hdf5: bool = False
    repo_id: str | None = None
    validation_fraction: float = 0.1
    workspace: WorkspaceBox = field(default_factory=lambda: DEFAULT_WORKSPACE)
    length_sigmas: float = 2.0
    # Std of the Gaussian noise on the executed arm actions (normalised units); the
    # dataset's labels stay the expert's clean actions. See optimus_tamp.datagen.noise.
    action_noise: float = 0.0
    action_noise_rotation: float | None = None  # ee_delta_pose rotation dims; None = the same
    # Record each object's position relative to the TCP in environment_state too
    # (the env's tcp_relative_state).
    tcp_relative_state: bool = False

    @property
    def noise(self) -> ActionNoise:
        return ActionNoise(self.action_noise, self.action_noise_rotation)

    def __post_init__(self) -> None:
        if self.plan_budget_s is None:
            from optimus_envs import recommended_plan_budget

            budget = recommended_plan_budget(self.env_id)
            object.__setattr__(
                self, "plan_budget_s", DEFAULT_PLAN_BUDGET_S if budget is None else budget
            )
        if self.num_demos < 1:
            raise InvalidInputError(f"--num-demos must be at least 1, got {self.num_demos}.")
        if self.workers < 1:
            raise InvalidInputError(f"--workers must be at least 1, got {self.workers}.")
        if not 0.0 <= self.validation_fraction < 1.0:
            raise InvalidInputError("The validation fraction must be in [0, 1).")
        ActionNoise(self.action_noise, self.action_noise_rotation)  # validates the stds

    @property
    def attempt_limit(self) -> int:
        return self.max_episodes if self.max_episodes is not None else 10 * self.num_demos + 20

    @property
    def dataset_repo_id(self) -> str:
        return self.repo_id or f"optimus/{self.env_id.split('/')[-1]}"

    @property
    def work_dir(self) -> Path:
        return self.out.parent / f".{self.out.name}.datagen"

    @property
    def dataset_obs_type(self) -> str:
        """The observation type recorded in the dataset."""
        return "state" if self.camera_names == () else "pixels_agent_pos_state"

    def env_kwargs(self, obs_type: str) -> dict[str, Any]:
        kwargs: dict[str, Any] = {"obs_type": obs_type, "control_mode": self.control_mode}
        if self.tcp_relative_state:
            kwargs["tcp_relative_state"] = True
        if obs_type != "state":
            kwargs["image_size"] = self.image_size
            if self.camera_names is not None:
                kwargs["camera_names"] = list(self.camera_names)
        return kwargs

    def identity(self) -> dict[str, Any]:
        """What must match for a rerun to resume (everything that changes episodes)."""
        return {
            "env_id": self.env_id,
            "seed": self.seed,
            "control_mode": self.control_mode,
            "image_size": self.image_size,
            "camera_names": None if self.camera_names is None else list(self.camera_names),
            "plan_budget_s": self.plan_budget_s,
            "stall_steps": self.stall_steps,
            "plan_shard_size": self.plan_shard_size,
            "workspace": asdict(self.workspace),
            "action_noise": self.action_noise,
            "action_noise_rotation": self.action_noise_rotation,
        } | ({"tcp_relative_state": True} if self.tcp_relative_state else {})

    def dataset_settings(self) -> dict[str, Any]:
        """Everything that decides a finished dataset's contents: what made its episodes,
        and which of them were kept and held out."""
        return self.identity() | {
            "num_demos": self.num_demos,
            "validation_fraction": self.validation_fraction,
            "length_sigmas": self.length_sigmas,
        }


def check_or_write_identity(config: DatagenConfig) -> None:
    """Fail if the work directory was started by a command that makes other episodes."""
    path = config.work_dir / "config.json"
    identity = json.loads(json.dumps(config.identity()))
    if path.exists():
        previous = json.loads(path.read_text())
        if previous != identity:
            changed = sorted(k for k in identity if previous.get(k) != identity[k])
            raise InvalidInputError(
                f"{config.work_dir} holds an interrupted run with different settings "
                f"({', '.join(changed)}). Rerun with the same arguments to resume, or delete "
                "that directory to start over."
            )
        return
    config.work_dir.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(identity, indent=1))


DATASET_SETTINGS_NAME = "datagen_config.json"


def write_dataset_settings(config: DatagenConfig, root: Path) -> None:
    """Record in the dataset the settings that made it, so that it says how it was made
    (its action noise, say) and a rerun with other settings cannot pass for it."""
    (root / DATASET_SETTINGS_NAME).write_text(json.dumps(config.dataset_settings(), indent=1))


def check_dataset_settings(config: DatagenConfig, root: Path) -> None:
    """Fail if the finished dataset at ``root`` was made with other settings than ``config``.

    Datasets from before the settings were recorded carry no record; only their env id and
    size (checked by the caller) can be compared.
    """
    path = root / DATASET_SETTINGS_NAME
    if not path.is_file():
        return
    recorded = json.loads(path.read_text())
    wanted = json.loads(json.dumps(config.dataset_settings()))
    changed = sorted(k for k in wanted.keys() | recorded.keys() if recorded.get(k) != wanted.get(k))
    if changed:
        details = ", ".join(
            f"{k}: {recorded.get(k)!r} there, {wanted.get(k)!r} asked" for k in changed
        )
        raise DatasetConflictError(
            f"{root} already holds a finished dataset made with other settings ({details}); "
            "choose another --out, or delete it to regenerate."
        )
