"""rosbag2 bags in MCAP storage, read back with an independent reader (the mcap library's, with
mcap-ros2-support decoding Jazzy's message definitions), from the writer alone and from the
recorder node recording a running node set (``origami bringup --record`` and ``origami record``)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from origami_ros.experiments.bag import BagWriter, OfferedQos, read_joint_states, typestore
from ros_harness import REPO, domain_for_this_run, ros_env, wait_for


def read_with_mcap(bag: Path) -> tuple[dict[str, str], dict[str, list]]:
    """{topic: schema name} and {topic: [(log time ns, decoded message), ...]} of the bag's MCAP file."""
    (file,) = bag.glob("*.mcap")
    with open(file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        assert {c.message_encoding for c in summary.channels.values()} <= {"cdr"}
        messages: dict[str, list] = {t: [] for t in types}
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            messages[channel.topic].append((message.log_time, decoded))
    return types, messages


def stamps(messages: list) -> list[float]:
    return [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for _, m in messages]


def test_a_written_bag_reads_back_with_the_mcap_library_and_its_metadata_counts_it(tmp_path):
    store = typestore()
    JointState, Header, Time = (store.types[n] for n in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header",
                                                         "builtin_interfaces/msg/Time"))
    bag = tmp_path / "bag"
    with BagWriter(bag) as writer:
        for k in range(5):
            msg = JointState(header=Header(stamp=Time(sec=k, nanosec=500), frame_id=""), name=["a", "b"],
                             position=np.array([0.1 * k, -0.1 * k]), velocity=np.zeros(0), effort=np.zeros(0))
            writer.write_message("/joint_states", msg, "sensor_msgs/msg/JointState", 1_000 + k)
        writer.add_topic("/commands", "std_msgs/msg/Float64MultiArray", OfferedQos(reliable=False, latched=True))
    types, messages = read_with_mcap(bag)
    assert types == {"/joint_states": "sensor_msgs/msg/JointState", "/commands": "std_msgs/msg/Float64MultiArray"}
    assert [t for t, _ in messages["/joint_states"]] == [1_000 + k for k in range(5)]
    assert [list(m.position) for _, m in messages["/joint_states"]][2] == pytest.approx([0.2, -0.2])
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["version"] == 9 and meta["message_count"] == 5
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts == {"/joint_states": 5, "/commands": 0}
    offered = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
               for t in meta["topics_with_message_count"]}
    assert offered["/joint_states"] == []
    assert (offered["/commands"][0]["reliability"], offered["/commands"][0]["durability"]) == \
        ("best_effort", "transient_local")
    series = read_joint_states(bag)
    assert series.names == ("a", "b") and series.position.shape == (5, 2)
    with pytest.raises(FileExistsError):
        BagWriter(bag)
    with pytest.raises(ValueError, match="not a Jazzy message type"):
        BagWriter(tmp_path / "other").add_topic("/x", "no_pkg/msg/Nothing")


def test_bringup_record_and_origami_record_write_bags_of_the_running_graph(tmp_path):
    env = ros_env(domain_for_this_run(130))
    whole, chosen = tmp_path / "whole", tmp_path / "chosen"
    bringup = subprocess.Popen([sys.executable, "-m", "origami_ros.cli", "bringup", "--mode", "sim", "--record",
                                str(whole)], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               start_new_session=True, text=True)
    try:
        record = subprocess.run([sys.executable, "-m", "origami_ros.cli", "record", str(chosen), "--topics",
                                 "joint_states", "/diagnostics", "--duration", "12"], cwd=REPO, env=env,
                                capture_output=True, text=True, timeout=90)
        assert record.returncode == 0, record.stderr
    finally:
        bringup.send_signal(signal.SIGINT)
        out, _ = bringup.communicate(timeout=60)
    assert bringup.returncode == 0, out
    types, messages = read_with_mcap(chosen)
    assert types == {"/joint_states": "sensor_msgs/msg/JointState",
                     "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray"}
    assert len(messages["/joint_states"]) > 20 and len(messages["/diagnostics"]) >= 2
    joint_stamps = stamps(messages["/joint_states"])
    # sim time: the sim node may publish the same stamp twice when its physics falls behind the
    # publish rate on a loaded machine, never an earlier one
    assert all(b >= a for a, b in zip(joint_stamps, joint_stamps[1:])), "joint_states stamps must not go back"
    assert len(set(joint_stamps)) > len(joint_stamps) // 2
    log_times = [t for t, _ in messages["/joint_states"]]
    assert all(b >= a for a, b in zip(log_times, log_times[1:]))
    assert list(messages["/joint_states"][0][1].name) == ["left_motor", "right_motor"]
    # the whole graph: every topic the sim node publishes, with the types it publishes them in
    types, messages = read_with_mcap(whole)
    for topic, kind in (("/joint_states", "sensor_msgs/msg/JointState"), ("/clock", "rosgraph_msgs/msg/Clock"),
                        ("/flex_state", "sensor_msgs/msg/PointCloud2"),
                        ("/flex_markers", "visualization_msgs/msg/MarkerArray")):
        assert types.get(topic) == kind and messages[topic], topic
    meta = yaml.safe_load((whole / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts["/joint_states"] == len(messages["/joint_states"])


def test_record_refuses_an_existing_folder(tmp_path):
    for argv in (["record", str(tmp_path)], ["bringup", "--mode", "sim", "--record", str(tmp_path)]):
        done = subprocess.run([sys.executable, "-m", "origami_ros.cli", *argv], cwd=REPO, capture_output=True,
                              text=True, timeout=60)
        assert done.returncode == 2 and "already exists" in done.stderr and "Traceback" not in done.stderr
