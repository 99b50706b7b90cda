"""The tracked sample bag: readable by rosbags, and replayed with equal counts."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import yaml

SAMPLE = Path(__file__).resolve().parents[1] / "bags" / "sample"
EXCLUDE = "^/rosout$|^/parameter_events$"


def _counts(bag: Path) -> dict[str, tuple[str, int]]:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: (t["topic_metadata"]["type"], t["message_count"])
            for t in meta["topics_with_message_count"]}


def test_sample_bag_is_small_and_rosbags_reads_every_message():
    from rosbags.rosbag2 import Reader

    assert sum(p.stat().st_size for p in SAMPLE.iterdir()) < 5 * 1024 * 1024
    counts = _counts(SAMPLE)
    seen: dict[str, int] = {}
    with Reader(SAMPLE) as reader:
        for conn, _t, raw in reader.messages():
            assert len(raw) > 0
            seen[conn.topic] = seen.get(conn.topic, 0) + 1
    assert seen == {t: n for t, (_ty, n) in counts.items() if n}
    assert counts["/agent_0/gradient"][1] == 300 and counts["/map"][1] == 1


@pytest.mark.ros
@pytest.mark.slow
def test_replaying_the_sample_bag_reproduces_its_topics_types_and_counts(launch, tmp_path):
    out = tmp_path / "replay"
    # every particle cloud of the (already decimated) sample is kept
    rec = launch(["msl-bag", "record", "-o", str(out), "-x", EXCLUDE, "--particles-every", "1"],
                 name="rec")
    time.sleep(1.0)
    play = launch(["msl-bag", "play", str(SAMPLE), "--rate", "10",
                   "--wait-for-subscribers", "20"], name="play")
    assert play.proc.wait(timeout=120) == 0, play.output()[-2000:]
    time.sleep(1.0)
    assert rec.stop(timeout=60) == 0
    recorded = {t: v for t, v in _counts(SAMPLE).items()
                if t not in ("/rosout", "/parameter_events")}
    assert _counts(out) == recorded
