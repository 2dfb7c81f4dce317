"""The README's main job: a TAMP expert video and a small TAMP dataset, end to end."""

import json

import av
from lerobot.datasets.lerobot_dataset import LeRobotDataset
from PIL import Image

from optimus_cli.main import main as optimus_main


def test_quickstart_writes_video_contact_sheet_and_dataset(tmp_path, capsys):
    assert (
        optimus_main(["quickstart", "--out", str(tmp_path), "--demos", "2", "--workers", "1"]) == 0
    )
    summary = json.loads((tmp_path / "rollout" / "summary.json").read_text())
    assert summary["success"] and summary["policy"] == "tamp"
    with av.open(str(tmp_path / "rollout" / "rollout.mp4")) as container:
        frames = sum(1 for _ in container.decode(video=0))
    assert frames == summary["steps"] + 1
    sheet = Image.open(tmp_path / "rollout" / "contact_sheet.png")
    assert sheet.width == 4 * 640 and sheet.height >= 480
    dataset = LeRobotDataset("optimus/Stack-v0", root=tmp_path / "dataset", video_backend="pyav")
    assert dataset.num_episodes == 2
    out = capsys.readouterr().out
    assert "kept (requested)" in out and "success" in out
