"""A battery of malformed inputs to the readers: each is refused with a ValueError or TypeError
that names the file (or the argument) and says what is wrong; nothing hangs, nothing is truncated.

The C3D cases are derived from the real treadmill recording (a directory, a truncation, garbage
bytes, an edited header field); the BVH cases from a two-joint file whose positions are known;
the array cases from a small walking figure; the data-set cases from the committed markers set.
Cases that crashed or hung the process before these checks existed run in a child process with
a timeout, so that a regression fails instead of taking the test run down with it.
"""
import json
import re
import struct
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from vlmm import _io
from vlmm.study import paths
from vlmm import motion
from vlmm.study.data import datasets


def refused(exc, where, what):
    """``pytest.raises(exc)`` whose message names ``where`` (a path or argument) and then ``what``."""
    return pytest.raises(exc, match=f"{re.escape(str(where))}.*{what}")


def in_child(code, timeout=120):
    """Run ``code`` in a fresh interpreter; its stdout, or a failure if it crashes or hangs."""
    run = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                         timeout=timeout, cwd=paths.ROOT, check=False)
    assert run.returncode == 0, f"child exited with {run.returncode}: {run.stderr[-2000:]}"
    return run.stdout


# ------------------------------------------------------------------ C3D
@pytest.fixture(scope="module")
def c3d_bytes(gait_path):
    pytest.importorskip("ezc3d")
    return gait_path.read_bytes()


def _header_word(data, word, value, fmt="<h"):
    """``data`` with 16-bit header word ``word`` (1-based, as the C3D manual counts) set to ``value``."""
    out = bytearray(data)
    struct.pack_into(fmt, out, 2 * (word - 1), value)
    return bytes(out)


def _garble(data, start, stop, seed=1):
    out = bytearray(data)
    out[start:stop] = np.random.default_rng(seed).integers(0, 256, stop - start, dtype=np.uint8).tobytes()
    return bytes(out)


PARAMS_AT = 512        # the treadmill file's parameter section starts in block 2 ...
DATA_AT = 61 * 512     # ... and its frames in block 62 (header word 9), 2944 bytes each
# Each case: derive the file's bytes from the real recording's, and the message that refuses it.
C3D_FILES = {
    "empty": (lambda d: b"", "is empty"),
    "bvh_text": (lambda d: b"HIERARCHY\nROOT Hips\n{\n}\nMOTION\n" + b"0 " * 400, "not a C3D file"),
    "random_bytes": (lambda d: np.random.default_rng(0).bytes(100_000), "not a C3D file"),
    "header_only": (lambda d: d[:600], "ends inside its parameter section"),
    "no_parameters": (lambda d: d[:512], "ends inside its parameter section"),
    "bad_magic": (lambda d: d[:1] + b"\x00" + d[2:], "not a C3D file"),
    "parameters_block_zero": (lambda d: b"\x00" + d[1:], "parameter section"),
    "mips_processor": (lambda d: d[:PARAMS_AT + 3] + b"\x56" + d[PARAMS_AT + 4:], "processor type"),
    "unknown_processor": (lambda d: d[:PARAMS_AT + 3] + b"\x07" + d[PARAMS_AT + 4:], "processor type"),
    "broken_parameter_chain": (lambda d: _garble(d, PARAMS_AT + 4, PARAMS_AT + 64), "parameter"),
    "half": (lambda d: d[:len(d) // 2], "truncated: its header promises 1206 frames"),
    "one_byte_short": (lambda d: d[:-1], "truncated: its header promises 1206 frames"),
    "no_frames": (lambda d: d[:DATA_AT], "truncated: its header promises 1206 frames"),
    "data_start_beyond_file": (lambda d: _header_word(d, 9, 30000), "data start at block 30000 but POINT:DATA_START"),
    "data_start_in_parameters": (lambda d: _header_word(d, 9, 10), "data start at block 10"),
    "garbage_frames": (lambda d: _garble(d, DATA_AT + 5000, DATA_AT + 6000), r"coordinates up to .* m"),
    "header_points_differ": (lambda d: _header_word(d, 2, 123), "123 points .* POINT:USED says 124"),
    "last_before_first": (lambda d: _header_word(d, 5, 40), "last frame"),
}


@pytest.mark.parametrize("case", sorted(C3D_FILES))
def test_c3d_malformed_file(case, c3d_bytes, tmp_path):
    make, what = C3D_FILES[case]
    path = tmp_path / f"{case}.c3d"
    path.write_bytes(make(c3d_bytes))
    with refused(ValueError, path, what):
        motion.read_c3d(path)


def test_c3d_directory_does_not_hang(c3d_bytes, tmp_path):
    # ezc3d 1.7.2 spins at 100 % CPU on a directory, and cannot be interrupted.
    (tmp_path / "walk.c3d").mkdir()
    out = in_child(f"""
        from vlmm import motion
        try:
            motion.read_c3d({str(tmp_path / 'walk.c3d')!r})
        except ValueError as exc:
            print(exc)
    """, timeout=60)
    assert f"{tmp_path / 'walk.c3d'} is a directory, not a file" in out


CUTS = (519, 516, 700, 4000, 20000, 31000)


def test_c3d_cut_in_the_parameter_section_does_not_crash(c3d_bytes, tmp_path):
    # ezc3d 1.7.2 dies with a segmentation fault on the file cut at 519 bytes. Every cut in one child
    # process (each child costs a second of start-up), one line per cut, in order.
    paths = [tmp_path / f"cut{cut}.c3d" for cut in CUTS]
    for cut, path in zip(CUTS, paths):
        path.write_bytes(c3d_bytes[:cut])
    paths = [str(p) for p in paths]
    out = in_child(f"""
        from vlmm import motion
        for path in {paths!r}:
            try:
                motion.read_c3d(path)
                print("read")
            except ValueError as exc:
                print(exc)
    """, timeout=60)
    lines = out.splitlines()
    assert len(lines) == len(CUTS)
    for path, line in zip(paths, lines):
        assert line.startswith(f"{path} ends inside its parameter section"), (path, line)


def test_c3d_parameter_section_sweep_neither_hangs_nor_crashes(c3d_bytes, tmp_path):
    # Cuts every 61 bytes through the header and parameter section, and 150 garbled stretches
    # of it, in one child process: each is refused with a ValueError naming the file, or read.
    src = tmp_path / "src.c3d"
    src.write_bytes(c3d_bytes[:DATA_AT + 2944 * 3])
    out = in_child(f"""
        import numpy as np
        from vlmm import motion
        src = open({str(src)!r}, "rb").read()
        path, outcomes = {str(tmp_path / "case.c3d")!r}, set()
        rng = np.random.default_rng(0)
        cases = [src[:cut] for cut in range(1, {DATA_AT}, 61)]
        for _ in range(150):
            at, n = int(rng.integers(512, {DATA_AT})), int(rng.integers(1, 40))
            cases.append(src[:at] + rng.bytes(n) + src[at + n:])
        for data in cases:
            open(path, "wb").write(data)
            try:
                motion.read_c3d(path)
                outcomes.add("read")
            except ValueError as exc:
                assert str(exc).startswith(path), exc
                outcomes.add("refused")
        print(len(cases), sorted(outcomes))
    """, timeout=300)
    assert out.split()[0] == "662" and "refused" in out


def test_c3d_missing_file(c3d_bytes, tmp_path):
    with refused(ValueError, tmp_path / "nowhere.c3d", "does not exist"):
        motion.read_c3d(tmp_path / "nowhere.c3d")


def test_c3d_path_not_a_path(c3d_bytes):
    with pytest.raises(TypeError, match="path must be a str or path, got int"):
        motion.read_c3d(42)


def _small_c3d(path, labels=("a", "b"), units="mm", rate=50, points=None, events=((0.06, "Left"),)):
    """A hand-made two-marker C3D file of five frames (ezc3d writes it)."""
    ezc3d = pytest.importorskip("ezc3d")
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c3d.add_parameter("POINT", "UNITS", units)
    if points is None:
        points = np.ones((4, 2, 5))
        points[:3] = np.arange(30.0).reshape(3, 2, 5)
    c3d["data"]["points"] = points
    c3d["data"]["meta_points"]["residuals"] = np.zeros((1, points.shape[1], points.shape[2]))
    for t, context in events:
        c3d.add_event([0, t], context=context, label="Foot Strike")
    c3d.write(str(path))
    return path


def test_c3d_fewer_labels_than_points(tmp_path):
    # ezc3d will not write such a file (it aborts), so edit POINT:LABELS from two labels of one
    # character (dimensions 1, 2) to one of two characters (2, 1): the record keeps its length.
    path = _small_c3d(tmp_path / "labels.c3d")
    raw = bytearray(path.read_bytes())
    at = raw.index(b"LABELS", 512) + len("LABELS") + 2          # past the name and the offset to the next
    assert raw[at:at + 4] == bytes([0xFF, 2, 1, 2])             # type char, 2 dimensions: 1 by 2
    raw[at + 2:at + 4] = bytes([2, 1])
    path.write_bytes(bytes(raw))
    with refused(ValueError, path, "labels 1 of its 2 points"):
        motion.read_c3d(path)


@pytest.mark.parametrize("rate", [0.0, -50.0, np.nan])
def test_c3d_bad_frame_rate(rate, tmp_path):
    # ezc3d will not write such a file (it aborts), so edit POINT:RATE, a float scalar of the POINT
    # group (parameter id 1): name length, id, name, offset to the next, type 4, no dimensions, value.
    path = _small_c3d(tmp_path / "rate.c3d", rate=50)
    raw = bytearray(path.read_bytes())
    at = raw.index(b"\x01RATE", 512) + 5 + 2
    assert raw[at:at + 6] == bytes([4, 0]) + struct.pack("<f", 50.0)
    raw[at + 2:at + 6] = struct.pack("<f", rate)
    raw[20:24] = struct.pack("<f", rate)                        # and the header's (ezc3d's fallback for 0)
    path.write_bytes(bytes(raw))
    with refused(ValueError, path, "POINT:RATE is .*: the frame rate must be positive"):
        motion.read_c3d(path)


def test_c3d_hand_made_file_is_read(tmp_path):
    rec = motion.read_c3d(_small_c3d(tmp_path / "ok.c3d"))
    assert rec.positions.shape == (5, 2, 3) and rec.events["frame"].tolist() == [3]


def _nan_points():
    p = np.ones((4, 2, 5))
    p[0, 1, 2] = np.nan
    return p


def _huge_points():
    p = np.ones((4, 2, 5))
    p[1, 0, 4] = 3e9
    return p


SMALL_C3D = {
    "unknown_units": (dict(units="furlong"), "POINT:UNITS 'furlong'"),
    "event_beyond_the_last_frame": (dict(events=((0.06, "Left"), (0.5, "Right"))),
                                    "1 of 2 events lie outside its 5 frames"),
    "nan_in_a_seen_point": (dict(points=_nan_points()), "not finite"),
    "absurd_magnitude": (dict(points=_huge_points()), r"coordinates up to 3e\+06 m"),
}


@pytest.mark.parametrize("case", sorted(SMALL_C3D))
def test_c3d_malformed_fields(case, tmp_path):
    kwargs, what = SMALL_C3D[case]
    path = _small_c3d(tmp_path / f"{case}.c3d", **kwargs)
    with refused(ValueError, path, what):
        motion.read_c3d(path)


# ------------------------------------------------------------------ BVH
BVH = """HIERARCHY
ROOT Hips
{
\tOFFSET 7 8 9
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Knee
\t{
\t\tOFFSET 10 0 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 4 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.04
0 0 0 0 0 0 0 0 0
1 2 3 90 90 0 0 90 90
"""
ROWS = "0 0 0 0 0 0 0 0 0\n1 2 3 90 90 0 0 90 90\n"


def _bvh(tmp_path, text, name="bad.bvh"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", ["MOTIONsensor", "MOTION", "HIERARCHY", "Frames:", "Time:", "Site"])
def test_bvh_joint_named_after_a_keyword_reads_like_any_other(name, tmp_path):
    want = motion.read_bvh(_bvh(tmp_path, BVH, "good.bvh"), end_sites=True)
    rec = motion.read_bvh(_bvh(tmp_path, BVH.replace("JOINT Knee", f"JOINT {name}")), end_sites=True)
    assert rec.names == ("Hips", name, f"{name}_end")
    np.testing.assert_array_equal(rec.positions, want.positions)


# Each case: the malformed text (as an edit of the valid file) and the message that refuses it.
BVH_TEXTS = {
    "channels_divide_evenly": (BVH.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 0")
                               .replace("Frames: 2", "Frames: 3"), "line 19 has 9 numbers, not the 6 channels"),
    "channels_do_not_divide": (BVH.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 2 Zrotation "
                                           "Xrotation"), "line 19 has 9 numbers, not the 8 channels"),
    "channel_count_beyond_names": (BVH.replace("CHANNELS 3 Zrotation Xrotation Yrotation",
                                               "CHANNELS 4 Zrotation Xrotation Yrotation"),
                                   "line 9: CHANNELS 4 lists 3 channels"),
    "unknown_channel": (BVH.replace("CHANNELS 3 Zrotation Xrotation", "CHANNELS 3 Wrotation Xrotation"),
                        "line 9: unknown channel 'Wrotation'"),
    "channel_count_not_a_number": (BVH.replace("CHANNELS 3", "CHANNELS three"), "line 9: CHANNELS"),
    "missing_frames_line": (BVH.replace("Frames: 2\n", ""), "no 'Frames:' line"),
    "missing_frame_time_line": (BVH.replace("Frame Time: 0.04\n", ""), "no 'Frame Time:' line"),
    "frames_not_an_integer": (BVH.replace("Frames: 2", "Frames: 2.5"), "'Frames:' must be"),
    "negative_frames": (BVH.replace("Frames: 2", "Frames: -2"), "'Frames:' must be"),
    "zero_frames_empty_motion": (BVH.replace("Frames: 2", "Frames: 0").replace(ROWS, ""), "no frames"),
    "empty_motion_section": (BVH.split("Frames:")[0], "no 'Frames:' line"),
    "zero_frame_time": (BVH.replace("Frame Time: 0.04", "Frame Time: 0"), "Frame Time must be positive"),
    "negative_frame_time": (BVH.replace("Frame Time: 0.04", "Frame Time: -0.04"), "Frame Time must be positive"),
    "nan_frame_time": (BVH.replace("Frame Time: 0.04", "Frame Time: nan"), "Frame Time must be positive"),
    "frame_time_not_a_number": (BVH.replace("Frame Time: 0.04", "Frame Time: fast"), "Frame Time"),
    "non_numeric_value": (BVH.replace("1 2 3 90", "1 2 x 90"), "line 20: 'x' is not a number"),
    "nan_in_a_frame": (BVH.replace("1 2 3 90", "1 2 nan 90"), "line 20: .*not finite"),
    "inf_in_a_frame": (BVH.replace("1 2 3 90", "1 2 inf 90"), "line 20: .*not finite"),
    "ragged_rows": (BVH.replace(ROWS, "0 0 0 0 0 0 0 0\n0 1 2 3 90 90 0 0 90 90\n"),
                    "line 19 has 8 numbers, not the 9 channels"),
    "fewer_rows_than_frames": (BVH.replace("Frames: 2", "Frames: 3"), "truncated: 'Frames: 3' but 2 rows"),
    "more_rows_than_frames": (BVH.replace("Frames: 2", "Frames: 1"), "'Frames: 1' but 2 rows"),
    "no_root": (BVH.replace("ROOT Hips", "JOINT Hips"), "not a BVH file"),
    "no_motion": (BVH.split("MOTION")[0], "not a BVH file"),
    "no_hierarchy": ("MOTION\nFrames: 1\nFrame Time: 0.04\n0\n", "not a BVH file"),
    "unclosed_brace": (BVH.replace("\t}\n}\n", "\t}\n"), "unbalanced braces"),
    "extra_closing_brace": (BVH.replace("\t}\n}\n", "\t}\n}\n}\n"), "unbalanced braces"),
    "offset_not_a_number": (BVH.replace("OFFSET 10 0 0", "OFFSET 10 zero 0"), "line 8: OFFSET"),
    "offset_too_short": (BVH.replace("OFFSET 10 0 0", "OFFSET 10 0"), "line 8: OFFSET"),
    "duplicate_joint_names": (BVH.replace("JOINT Knee", "JOINT Hips"), "joint name 'Hips' appears twice"),
    "absurd_magnitude": (BVH.replace("1 2 3 90", "1 2 3e12 90"), r"coordinates up to 3e\+10 m"),
    "joint_without_name": (BVH.replace("JOINT Knee", "JOINT"), "line 6: JOINT needs a name"),
}


@pytest.mark.parametrize("case", sorted(BVH_TEXTS))
def test_bvh_malformed_file(case, tmp_path):
    text, what = BVH_TEXTS[case]
    path = _bvh(tmp_path, text)
    with refused(ValueError, path, what):
        motion.read_bvh(path)


def test_bvh_binary_file(tmp_path):
    path = tmp_path / "walk.bvh"
    path.write_bytes(b"\x02\x50\xff\xfe" + bytes(range(256)) * 4)
    with refused(ValueError, path, "not a BVH file .*not text"):
        motion.read_bvh(path)


@pytest.mark.parametrize("case, what", [("missing", "does not exist"), ("directory", "is a directory"),
                                         ("empty", "is empty")])
def test_bvh_path_not_a_file(case, what, tmp_path):
    path = tmp_path / "walk.bvh"
    if case == "directory":
        path.mkdir()
    elif case == "empty":
        path.write_text("")
    with refused(ValueError, path, what):
        motion.read_bvh(path)


def test_bvh_bad_units_names_the_file(tmp_path):
    path = _bvh(tmp_path, BVH, "good.bvh")
    with refused(ValueError, "units", "one of"):
        motion.read_bvh(path, units="furlong")
    with pytest.raises(TypeError, match="path must be a str or path, got NoneType"):
        motion.read_bvh(None)


# ------------------------------------------------------- arrays
def walker(n=6):
    """Three points of a figure 1 m up: left hip, right hip (0.2 m apart along x), head."""
    t = np.arange(n)[:, None]
    base = np.array([[-0.1, 0.0, 1.0], [0.1, 0.0, 1.0], [0.0, 0.0, 1.7]])
    return base[None] + 0.01 * t[..., None] * np.array([1.0, 0.5, 0.0])


def _with(P, index, value):
    P = P.copy()
    P[index] = value
    return P


def _coincident():
    P = walker()
    P[:, 1] = P[:, 0]
    return P


def _stacked():
    P = walker()
    P[:, 1] = P[:, 0] + [0.0, 0.0, 0.5]        # right hip straight above the left: no facing direction
    return P


# Each case: from_positions arguments, the exception and the argument and problem it names.
FROM_POSITIONS = {
    "two_d": (dict(P=walker()[:, 0]), ValueError, "P", "must be 3-D"),
    "four_d": (dict(P=walker()[None]), ValueError, "P", "must be 3-D"),
    "two_coordinates": (dict(P=walker()[..., :2]), ValueError, "P", r"shape \(n_frames, n_points, 3\)"),
    "no_frames": (dict(P=walker()[:0]), ValueError, "P", "is empty"),
    "no_points": (dict(P=walker()[:, :0]), ValueError, "P", "is empty"),
    "complex": (dict(P=walker() + 1j), TypeError, "P", "complex"),
    "strings": (dict(P=walker().astype(str)), TypeError, "P", "array of numbers"),
    "objects": (dict(P=np.array([[[None, 1, 2]]], dtype=object)), TypeError, "P", "array of numbers"),
    "inf": (dict(P=_with(walker(), (2, 1, 0), np.inf)), ValueError, "P", "infinite"),
    "all_nan": (dict(P=np.full((3, 2, 3), np.nan)), ValueError, "P", "all NaN"),
    "point_seen_once": (dict(P=_with(walker(), (slice(1, None), 2), np.nan)), ValueError, "P",
                        "marker 2 is observed in fewer than two frames"),
    "across_same_point": (dict(across=(0, 0)), ValueError, "across", "two different points"),
    "across_coincide": (dict(P=_coincident(), across=(0, 1)), ValueError, "across",
                        "points 0 and 1 coincide"),
    "across_stacked_per_frame": (dict(P=_stacked(), across=(0, 1), facing="frame"), ValueError, "across",
                                 "in frame 0"),
    "across_three": (dict(across=(0, 1, 2)), ValueError, "across", "two point indices"),
    "across_out_of_range": (dict(across=(0, 7)), ValueError, "across", "must lie in 0 .. 2"),
    "centre_empty": (dict(centre=[]), ValueError, "centre", "is empty"),
    "centre_not_integers": (dict(centre=[0.5]), TypeError, "centre", "integers"),
    "centre_negative": (dict(centre=[-1]), ValueError, "centre", "must lie in 0 .. 2"),
    "fps_zero": (dict(fps=0), ValueError, "fps", "must be positive"),
    "fps_negative": (dict(fps=-50), ValueError, "fps", "must be positive"),
    "fps_nan": (dict(fps=float("nan")), ValueError, "fps", "must be finite"),
    "fps_inf": (dict(fps=float("inf")), ValueError, "fps", "must be finite"),
    "fps_string": (dict(fps="50"), TypeError, "fps", "real number"),
    "fps_bool": (dict(fps=True), TypeError, "fps", "real number"),
    "fps_complex": (dict(fps=50j), TypeError, "fps", "real number"),
    "target_fps_zero": (dict(target_fps=0), ValueError, "target_fps", "must be positive"),
    "target_fps_nan": (dict(target_fps=float("nan")), ValueError, "target_fps", "must be finite"),
    "up_x": (dict(up="x"), ValueError, "up", "'z' or 'y'"),
    "up_upper_case": (dict(up="Y"), ValueError, "up", "'z' or 'y'"),
    "up_list": (dict(up=["z"]), ValueError, "up", "'z' or 'y'"),
    "facing_unknown": (dict(across=(0, 1), facing="frames"), ValueError, "facing", "'sequence' or 'frame'"),
    "scale_zero": (dict(scale=0), ValueError, "scale", "must be positive"),
    "scale_too_small": (dict(scale=0.1), ValueError, "a point lies", "beyond scale / 2 = 0.05 m"),
}


@pytest.mark.parametrize("case", sorted(FROM_POSITIONS))
def test_from_positions_malformed(case):
    kwargs, exc, name, what = FROM_POSITIONS[case]
    kwargs = dict(dict(P=walker(), fps=50), **kwargs)
    with refused(exc, name, what):
        motion.from_positions(**kwargs)


OTHER_ARRAYS = {
    "object_centred_complex": (motion.object_centred, dict(X=walker() + 0j), TypeError, "X", "complex"),
    "object_centred_nan": (motion.object_centred, dict(X=_with(walker(), (0, 0, 0), np.nan)), ValueError, "X",
                           "NaN"),
    "object_centred_same_point": (motion.object_centred, dict(X=walker(), across=[1, 1]), ValueError, "across",
                                  "two different points"),
    "to_configuration_two_d": (motion.to_configuration, dict(X_obj=np.zeros((5, 3))), ValueError, "X_obj",
                               "must be 3-D"),
    "to_configuration_nan": (motion.to_configuration, dict(X_obj=np.full((2, 1, 3), np.nan)), ValueError,
                             "X_obj", "NaN"),
    "to_configuration_complex": (motion.to_configuration, dict(X_obj=np.zeros((2, 1, 3)) + 1j), TypeError,
                                 "X_obj", "complex"),
    "to_configuration_last_axis": (motion.to_configuration, dict(X_obj=np.zeros((2, 1, 2))), ValueError,
                                   "X_obj", r"shape \(n_frames, n_points, 3\)"),
    "from_configuration_complex": (motion.from_configuration, dict(C=np.full((2, 3), 0.5 + 1j)), TypeError,
                                   "C", "complex"),
    "from_configuration_strings": (motion.from_configuration, dict(C=np.array([["a", "b", "c"]])), TypeError,
                                   "C", "array of numbers"),
}


@pytest.mark.parametrize("case", sorted(OTHER_ARRAYS))
def test_configuration_arrays_malformed(case):
    func, kwargs, exc, name, what = OTHER_ARRAYS[case]
    with refused(exc, name, what):
        func(**kwargs)


# ------------------------------------------------------- datasets.load
@pytest.fixture(scope="module")
def markers_arrays():
    with np.load(paths.DATA / "markers.npz", allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _data_set(folder, arrays=None, raw=None, manifest=None):
    """``folder`` holding a markers.npz (these arrays, or these bytes) and a manifest that vouches for it."""
    folder.mkdir(exist_ok=True)
    path = folder / "markers.npz"
    if raw is not None:
        path.write_bytes(raw)
    else:
        _io.write_npz(path, arrays)
    if manifest is None:
        manifest = {"format": datasets.FORMAT, "version": datasets.VERSION, "files": {},
                    "datasets": {"markers": {"file": path.name, "sha256": _io.sha256(path),
                                             "generator": _recorded_generator()}}}
    (folder / datasets.MANIFEST).write_text(manifest if isinstance(manifest, str) else json.dumps(manifest))
    return path


def _recorded_generator():
    """The generator record of the committed markers data (what ``datasets.status`` compares against)."""
    return json.loads((paths.DATA / datasets.MANIFEST).read_text())["datasets"]["markers"]["generator"]


def _edit(arrays, **changes):
    out = dict(arrays)
    for k, v in changes.items():
        if v is None:
            del out[k]
        else:
            out[k] = v
    return out


NPZ_CASES = {
    "C_one_d": (lambda a: _edit(a, train0_C=a["train0_C"][:, 0]), "train0_C must be 2-D"),
    "C_other_width": (lambda a: _edit(a, train1_C=a["train1_C"][:, :30]),
                      "train1_C has 30 columns, train0_C 39"),
    "labels_shorter": (lambda a: _edit(a, train0_labels=a["train0_labels"][:-5]),
                       r"train0_labels has \d+ frames, train0_C \d+"),
    "rep_missing": (lambda a: _edit(a, train2_rep=None), "has no train2_rep"),
    "C_outside_unit_cube": (lambda a: _edit(a, test0_C=a["test0_C"] + 2), r"test0_C has values outside \[0, 1\]"),
    "C_nan": (lambda a: _edit(a, test1_C=_with(a["test1_C"], (3, 3), np.nan)), r"test1_C has values outside"),
    "C_strings": (lambda a: _edit(a, train0_C=a["train0_C"].astype(str)), "train0_C must hold numbers"),
    "no_test_sequences": (lambda a: {k: v for k, v in a.items() if not k.startswith("test")},
                          "no test sequence"),
    "no_sequences": (lambda a: {"background": np.zeros(3)}, "no train sequence"),
}


@pytest.mark.parametrize("case", sorted(NPZ_CASES))
def test_load_malformed_arrays(case, markers_arrays, tmp_path):
    make, what = NPZ_CASES[case]
    path = _data_set(tmp_path / "data", make(markers_arrays))
    with refused(ValueError, path, what):
        datasets.load("markers", tmp_path / "data", regenerate=False)


def _pickled_npz(tmp_path):
    import io
    buf = io.BytesIO()
    np.savez(buf, train0_C=np.array([None, 1], dtype=object))
    return buf.getvalue()


LOAD_FILES = {
    "corrupt_npz": (dict(raw=b"PK\x03\x04 not really a zip file"), "markers.npz", "not a readable .npz"),
    "garbage_npz": (dict(raw=np.random.default_rng(0).bytes(4000)), "markers.npz", "not a readable .npz"),
    "pickled_npz": (dict(raw=None), "markers.npz", "object arrays"),
    "manifest_invalid_json": (dict(manifest="{not json"), "manifest.json", "not valid JSON"),
    "manifest_a_list": (dict(manifest="[1, 2]"), "manifest.json", "not a vlmm-synthetic-data manifest"),
    "manifest_other_format": (dict(manifest=json.dumps({"format": "csv"})), "manifest.json",
                              "not a vlmm-synthetic-data manifest"),
    "manifest_entry_without_sha": (dict(manifest=json.dumps({"format": datasets.FORMAT, "datasets": {
        "markers": {"file": "markers.npz"}}})), "manifest.json", "entry for markers lacks"),
}


@pytest.mark.parametrize("case", sorted(LOAD_FILES))
def test_load_malformed_files(case, markers_arrays, tmp_path):
    kwargs, fname, what = LOAD_FILES[case]
    folder = tmp_path / "data"
    if case == "pickled_npz":
        kwargs = dict(raw=_pickled_npz(tmp_path))
    _data_set(folder, markers_arrays, **kwargs)
    with refused(ValueError, folder / fname, what):
        datasets.load("markers", folder, regenerate=False)


def test_load_missing_manifest(markers_arrays, tmp_path):
    _data_set(tmp_path, markers_arrays)
    (tmp_path / datasets.MANIFEST).unlink()
    with refused(ValueError, tmp_path / datasets.MANIFEST, "does not exist"):
        datasets.load("markers", tmp_path, regenerate=False)


def test_load_missing_folder(tmp_path):
    with refused(ValueError, tmp_path / "nowhere", "does not exist"):
        datasets.load("markers", tmp_path / "nowhere", regenerate=False)


def test_load_folder_is_a_file(tmp_path):
    (tmp_path / "data").write_text("")
    with refused(ValueError, tmp_path / "data", "is not a folder"):
        datasets.load("markers", tmp_path / "data")


@pytest.mark.parametrize("name, exc", [("video", ValueError), ("", ValueError), (3, TypeError),
                                       (None, TypeError)])
def test_load_unknown_name(name, exc):
    with refused(exc, "name", "must be one of"):
        datasets.load(name)


def test_load_folder_not_a_path():
    with refused(TypeError, "folder", "str or path, got int"):
        datasets.load("markers", 3)
