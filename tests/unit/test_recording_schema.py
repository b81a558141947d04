"""Recording formats without ROS: schema text as rosbag2 builds it, QoS text, writer and damage-tolerant reader."""
import errno
import json
import os
import re
from pathlib import Path

import pytest
import yaml

from mb_recording.reader import read_recording
from mb_recording.schema import QosProfile, message_definition, offered_qos_profiles_yaml, type_hash
from mb_recording.writer import McapRecordingWriter, decode_rig_config

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
              "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80


def share(package: str) -> Path:
    for prefix in os.environ["AMENT_PREFIX_PATH"].split(os.pathsep):
        if (Path(prefix) / "share" / package).is_dir():
            return Path(prefix) / "share" / package
    raise LookupError(package)


def line_by_line_definition(type_name: str) -> str:
    """An independent construction of rosbag2's ros2msg text: field lines split by hand, no regular expression."""
    seen = set()

    def text_of(name: str) -> str:
        package, *_, leaf = name.split("/")
        return (share(package) / "msg" / f"{leaf}.msg").read_text()

    def walk(name: str) -> str:
        text = text_of(name)
        package = name.split("/")[0]
        dependencies = set()
        for line in text.splitlines():
            code = line.split("#", 1)[0].split()
            if len(code) < 2:
                continue
            field_type = code[0].split("[", 1)[0]
            if field_type.split("<", 1)[0] in PRIMITIVES:
                continue
            dependencies.add(field_type if "/" in field_type else f"{package}/{field_type}")
        out = text
        for dependency in sorted(dependencies):
            if dependency not in seen:
                seen.add(dependency)
                out += "\n" + SEPARATOR + "\nMSG: " + dependency + "\n" + walk(dependency)
        return out

    return walk(type_name)


def test_imu_schema_equals_rosbag2_construction():
    text = message_definition("sensor_msgs/msg/Imu")
    assert text == line_by_line_definition("sensor_msgs/msg/Imu")
    # The root file verbatim first, then the dependencies depth first, sorted at each level (rosbag2's order
    # for sensor_msgs/msg/Imu).
    assert text.startswith((share("sensor_msgs") / "msg" / "Imu.msg").read_text() + "\n" + SEPARATOR + "\n")
    assert re.findall(r"^MSG: (.+)$", text, flags=re.M) == [
        "geometry_msgs/Quaternion", "geometry_msgs/Vector3", "std_msgs/Header", "builtin_interfaces/Time"]
    # Each dependency's text follows its header verbatim.
    parts = text.split("\n" + SEPARATOR + "\n")
    assert parts[4] == "MSG: builtin_interfaces/Time\n" + (share("builtin_interfaces") / "msg" / "Time.msg").read_text()


def test_schema_matches_rosbag2s_own_test_literal(tmp_path):
    """rosbag2_cpp's test_local_message_definition_source (can_find_msg_deps) expects exactly this text."""
    folder = tmp_path / "share" / "rosbag2_test_msgdefs" / "msg"
    folder.mkdir(parents=True)
    (folder / "ComplexMsg.msg").write_text("rosbag2_test_msgdefs/BasicMsg b\n")
    (folder / "BasicMsg.msg").write_text("float32 c\n")
    expected = ("rosbag2_test_msgdefs/BasicMsg b\n"
                "\n"
                "================================================================================\n"
                "MSG: rosbag2_test_msgdefs/BasicMsg\n"
                "float32 c\n")
    assert message_definition("rosbag2_test_msgdefs/ComplexMsg", prefixes=[tmp_path]) == expected


def test_every_mb_interfaces_schema_is_the_independent_construction():
    for path in sorted((share("mb_interfaces") / "msg").glob("*.msg")):
        name = f"mb_interfaces/msg/{path.stem}"
        assert message_definition(name) == line_by_line_definition(name), name


def test_type_hash_is_the_generated_one():
    data = json.loads((share("sensor_msgs") / "msg" / "Imu.json").read_text())
    assert type_hash("sensor_msgs/msg/Imu") == data["type_hashes"][0]["hash_string"]
    assert type_hash("sensor_msgs/msg/Imu").startswith("RIHS01_")


def test_offered_qos_yaml_round_trips_and_is_rosbag2_layout():
    profile = QosProfile(reliability="best_effort", depth=1, deadline_ns=1_500_000_000)
    text = offered_qos_profiles_yaml([profile, QosProfile()])
    parsed = yaml.safe_load(text)
    assert [QosProfile.from_dict(p) for p in parsed] == [profile, QosProfile()]
    assert text.splitlines()[:6] == ["- history: keep_last", "  depth: 1", "  reliability: best_effort",
                                     "  durability: volatile", "  deadline:", "    sec: 1"]
    assert offered_qos_profiles_yaml([]) == ""


def serialized_strings(count: int) -> list[bytes]:
    """CDR of std_msgs/String 'message <i>' built by hand (encapsulation, length with NUL, text, padding)."""
    out = []
    for i in range(count):
        text = f"message {i}".encode() + b"\0"
        out.append(b"\x00\x01\x00\x00" + len(text).to_bytes(4, "little") + text)
    return out


def write_bag(folder: Path, count: int, **options) -> list[Path]:
    with McapRecordingWriter(folder, **options) as writer:
        writer.add_topic("/chatter", "std_msgs/msg/String", [QosProfile()])
        for i, data in enumerate(serialized_strings(count)):
            writer.write("/chatter", data, log_time_ns=1_000_000 * i, publish_time_ns=1_000_000 * i + 5)
    return writer.paths


def test_writer_splits_by_size_and_all_files_read_back(tmp_path):
    paths = write_bag(tmp_path / "bag", 3000, max_bag_size=16_000, chunk_size=4000,
                      rig_config={"preset": "wang2005", "params": {"m_kg": 1.5}})
    assert [p.name for p in paths[:3]] == ["bag_0.mcap", "bag_1.mcap", "bag_2.mcap"]
    reader = read_recording(tmp_path / "bag")
    messages = list(reader)
    assert reader.damage.intact, reader.damage.summary()
    assert [m.data for m in messages] == serialized_strings(3000)
    assert [(m.log_time, m.publish_time) for m in messages[:2]] == [(0, 5), (1_000_000, 1_000_005)]
    assert decode_rig_config(reader.metadata["mb_rig"]) == {"preset": "wang2005", "params": {"m_kg": 1.5}}
    info = yaml.safe_load(reader.metadata["rosbag2"]["serialized_metadata"])["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["message_count"] == 3000
    assert info["relative_file_paths"] == [p.name for p in paths]
    on_disk = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert sum(f["message_count"] for f in on_disk["files"]) == 3000


def test_a_batch_splits_where_single_writes_split(tmp_path):
    """write_batch checks the split before each message: the files hold what writing one at a time gives them."""
    data = serialized_strings(3000)
    sizes = [1, 37, 200, 5, 512] * 30
    batches, start = [], 0
    for size in sizes:
        batches.append((start, data[start:start + size]))
        start += size
    options = dict(max_bag_size=16_000, chunk_size=4000)
    with McapRecordingWriter(tmp_path / "one", **options) as writer:
        writer.add_topic("/chatter", "std_msgs/msg/String")
        for first, batch in batches:
            for k, message in enumerate(batch):
                writer.write("/chatter", message, first * 1000, first + k)
    with McapRecordingWriter(tmp_path / "batch", **options) as writer:
        writer.add_topic("/chatter", "std_msgs/msg/String")
        for first, batch in batches:
            writer.write_batch("/chatter", [(m, first + k) for k, m in enumerate(batch)], first * 1000)

    def files(folder):
        info = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        read = [[(m.data, m.log_time, m.publish_time) for m in read_recording(folder / f["path"])]
                for f in info["files"]]
        assert [f["message_count"] for f in info["files"]] == [len(r) for r in read]
        return read, [(f["starting_time"], f["duration"]) for f in info["files"]]
    assert len(files(tmp_path / "one")[0]) > 3
    assert files(tmp_path / "batch") == files(tmp_path / "one")


def test_writer_splits_by_duration(tmp_path):
    paths = write_bag(tmp_path / "bag", 1000, max_bag_duration_ns=250_000_000)  # 1 ms apart: 4 files
    assert len(paths) == 4
    assert sum(1 for _ in read_recording(tmp_path / "bag")) == 1000


def cut_inside_last_chunk(path: Path) -> None:
    """Cut the file half way through its last chunk: what a writer killed while writing that chunk leaves."""
    from mcap.reader import make_reader
    with open(path, "rb") as handle:
        last = max(make_reader(handle).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    path.write_bytes(path.read_bytes()[: last.chunk_start_offset + last.chunk_length // 2])


def test_truncated_file_gives_its_complete_part_and_counts_the_rest(tmp_path):
    (path,) = write_bag(tmp_path / "bag", 2000, chunk_size=20_000)
    cut_inside_last_chunk(path)
    reader = read_recording(path)
    messages = list(reader)
    assert 0 < len(messages) < 2000
    assert [m.data for m in messages] == serialized_strings(len(messages))  # a prefix, intact
    damage = reader.damage
    assert not damage.intact and not damage.messages_lost_exact
    # The cut chunk is uncompressed: its complete records are recovered, and the lost count is an estimate
    # from the missing bytes and the mean record size: within 2 % of the truth.
    assert len(messages) > 1900 * 0.5
    assert abs(len(messages) + damage.messages_lost - 2000) <= 40, damage.summary()
    assert damage.bytes_unreadable > 0
    lost_from, lost_to = damage.lost_spans_ns[0]
    assert lost_from == messages[-1].log_time and lost_to == 1999 * 1_000_000
    assert "messages lost" in damage.summary() and "bytes unreadable" in damage.summary()


def test_corrupt_chunk_is_skipped_and_counted_exactly(tmp_path):
    (path,) = write_bag(tmp_path / "bag", 2000, chunk_size=2000)
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 16] = bytes(16)  # inside a chunk's records: its CRC fails
    path.write_bytes(bytes(data))
    reader = read_recording(path)
    messages = list(reader)
    damage = reader.damage
    assert not damage.intact
    assert damage.messages_lost_exact, damage.summary()
    assert len(messages) + damage.messages_lost == 2000
    assert 0 < damage.messages_lost < 200


def test_unwritable_path_and_full_disk_raise_oserror_naming_the_path(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(OSError, match=re.escape(str(blocker / "bag"))):
        McapRecordingWriter(blocker / "bag")
    folder = tmp_path / "full"
    folder.mkdir()
    (folder / "full_0.mcap").symlink_to("/dev/full")
    writer = McapRecordingWriter(folder, chunk_size=1000)
    writer.add_topic("/chatter", "std_msgs/msg/String")
    with pytest.raises(OSError, match="no space left") as raised:
        for data in serialized_strings(1000):
            writer.write("/chatter", data, 0, 0)
    assert raised.value.errno == errno.ENOSPC and str(folder / "full_0.mcap") in str(raised.value)
    writer.close()


def test_bad_writer_options_name_the_parameter(tmp_path):
    with pytest.raises(ValueError, match="compression='lz5'"):
        McapRecordingWriter(tmp_path / "x", compression="lz5")
    with pytest.raises(ValueError, match="max_bag_size=-1"):
        McapRecordingWriter(tmp_path / "y", max_bag_size=-1)
