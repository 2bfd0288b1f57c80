"""Motion capture in: C3D markers and BVH skeletons to configuration vectors (Section 2.1.2).

One code path turns 3-D point trajectories, synthetic or recorded, into the
paper's configuration vectors: fill occlusion gaps (:func:`fill_gaps`),
optionally resample (:func:`resample`), move to object-centred coordinates
(:func:`object_centred`) and normalise with a fixed scale into [0, 1]
(:func:`to_configuration`). :func:`from_positions` does all four;
:mod:`vlmm.study.data.markers` uses it for the synthetic markers.

>>> from vlmm import motion
>>> rec = motion.read_bvh("walk.bvh", units="cm")        # doctest: +SKIP
>>> C = motion.from_positions(rec.positions, rec.fps, up="y", target_fps=50)  # doctest: +SKIP

C3D files are read with ``ezc3d``. BVH files are read here: of the BVH
libraries on PyPI, ``bvhtools`` 1.6.0 (maintained) gets standard files right
but silently ignores a joint with fewer than three rotation channels, loops
over frames in Python and requires a graphics stack (raylib, matplotlib);
``bvhio`` 1.5.4 computes in single precision, takes seconds to parse a 5 MB
file and returns no End Sites; ``bvh`` (last release 2017) parses but does no
kinematics, and ``bvhtoolbox`` has had no release since 2020. Forward
kinematics vectorised over frames is thirty lines with
``scipy.spatial.transform.Rotation``; on the "acting" recording it agrees with
``bvhtools`` to 1e-15 m.
"""
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from ._checks import check_array, check_float, check_index_array

# Length in metres that maps onto [0, 1]: object-centred coordinates within
# ±SCALE/2 of the centre. Fixed, not fitted per sequence, so that the same
# pose gives the same configuration in every recording.
SCALE = 2.8
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}
# Coordinates beyond a kilometre are no capture volume: corrupted bytes or a
# wrong unit. The readers refuse them rather than return them.
MAX_METRES = 1e3
# Left and right points of ``object_centred(across=...)`` closer than this in
# the horizontal plane (a micrometre) give no facing direction.
MIN_ACROSS = 1e-6
EVENT_DTYPE = np.dtype([("label", "U32"), ("context", "U16"), ("time", "f8"), ("frame", "i8")])


@dataclass
class Recording:
    """Point trajectories read from a capture file.

    Attributes
    ----------
    positions : ndarray, shape (n_frames, n_points, 3)
        Marker or joint positions in metres, in the file's own axes; NaN where
        a marker was not seen.
    fps : float
        Frames per second.
    names : tuple of str, length n_points
        Marker or joint names.
    units : str
        The file's length unit (positions are converted from it to metres).
    parents : ndarray of int, shape (n_points,), or None
        Index of each joint's parent (-1 for the root); None for markers.
    events : ndarray of :data:`EVENT_DTYPE`, shape (n_events,)
        Labelled instants sorted by time: ``label`` (e.g. "Foot Strike"),
        ``context`` (e.g. "Left"), ``time`` in seconds from the first frame
        and ``frame``, the index into ``positions`` nearest that time.
    """
    positions: np.ndarray
    fps: float
    names: tuple
    units: str
    parents: np.ndarray = None
    events: np.ndarray = field(default_factory=lambda: np.zeros(0, EVENT_DTYPE))

    def select(self, names):
        """The same recording with only the points ``names``, in that order (parents dropped)."""
        missing = [n for n in names if n not in self.names]
        if missing:
            raise ValueError(f"names not in the recording: {missing}")
        idx = [self.names.index(n) for n in names]
        return Recording(self.positions[:, idx], self.fps, tuple(names), self.units, None, self.events)


def _positive(value, name):
    value = check_float(value, name)
    if value <= 0:
        raise ValueError(f"{name} must be positive, got {value}")
    return value


def _to_metres(units):
    if units not in UNITS:
        raise ValueError(f"units must be one of {sorted(UNITS)}, got {units!r}")
    return UNITS[units]


# ---------------------------------------------------------------- files
def _check_file(path):
    """``path`` as a Path to an existing, non-empty regular file (a directory or a pipe could block a reader)."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or path, got {type(path).__name__} {path!r}")
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path} does not exist")
    if path.is_dir():
        raise ValueError(f"{path} is a directory, not a file")
    if not path.is_file():
        raise ValueError(f"{path} is not a regular file")
    if path.stat().st_size == 0:
        raise ValueError(f"{path} is empty")
    return path


def _check_magnitude(path, X):
    """Refuse coordinates beyond :data:`MAX_METRES`: corrupted bytes or a wrong unit, not a capture."""
    finite = np.abs(X[np.isfinite(X)])
    if finite.size and finite.max() > MAX_METRES:
        raise ValueError(f"{path} has coordinates up to {finite.max():.3g} m, beyond {MAX_METRES:g} m: "
                         "corrupted data or the wrong units")


# ---------------------------------------------------------------- C3D
def _c3d_header(path):
    """The header words ezc3d does not check, after walking the parameter section as ezc3d will.

    ezc3d 1.7.2 follows the chain of parameter records without checking that
    it stays inside the file: cut inside the parameter section it crashes
    (segmentation fault), and with a broken chain it can loop for ever. Each
    record here is checked to lie inside the file and to end exactly where the
    next begins (as ezc3d then requires); each is at least five bytes long, so
    the walk ends, and ezc3d, reading the same records, reads inside the file.
    """
    size = path.stat().st_size
    with open(path, "rb") as f:
        head = f.read(512)
        if len(head) < 512 or head[1] != 0x50:
            raise ValueError(f"{path} is not a C3D file (no 512-byte header whose second byte is 0x50)")
        block = head[0]
        if block < 2:
            raise ValueError(f"{path}: its header puts the parameter section in block {block}, "
                             "before the end of the header")
        start = 512 * (block - 1)
        f.seek(start)
        params = f.read(512 * 255)  # the section's length in blocks is one byte
    cut = (f"{path} ends inside its parameter section (file of {size} bytes)" if len(params) < 512 * 255 else
           f"{path}: its parameter section runs past 255 blocks")
    if len(params) < 4:
        raise ValueError(cut)
    processor = params[3]
    if processor not in (84, 85):
        raise ValueError(f"{path}: processor type {processor} in its parameter section is not 84 (Intel) or "
                         "85 (DEC); 86 (MIPS, big-endian) is not read by ezc3d")
    pos, groups, floats = 4, {}, {}
    while True:
        if pos + 2 > len(params):
            raise ValueError(cut)
        n_chars, ident = struct.unpack_from("<bb", params, pos)
        if n_chars == 0:
            break
        if ident == 0:
            raise ValueError(f"{path}: parameter record at byte {start + pos} belongs to no group (id 0)")
        body = pos + 2 + abs(n_chars) + 2
        try:
            (step,) = struct.unpack_from("<H", params, body - 2)
            name = params[pos + 2:pos + 2 + abs(n_chars)].decode("latin-1").upper()
            if ident < 0:  # a group: description length and description
                groups[-ident] = name
                end = body + 1 + _c3d_length(path, params, body, start)
            else:          # a parameter: type, dimensions, values, description length and description
                kind, ndim = struct.unpack_from("<bb", params, body)
                if kind not in (-1, 1, 2, 4) or not 0 <= ndim <= 7:
                    raise ValueError(f"{path}: parameter record at byte {start + pos} has type {kind} and {ndim} "
                                     "dimensions (types are -1, 1, 2, 4; at most 7 dimensions)")
                dims = params[body + 2:body + 2 + ndim]
                n_values = int(np.prod(list(dims))) if ndim else int(kind != -1)
                values_end = body + 2 + ndim + n_values * abs(kind)
                if kind == 4 and n_values == 1 and processor == 84:
                    floats[ident, name] = struct.unpack_from("<f", params, values_end - 4)[0]
                end = values_end + 1 + _c3d_length(path, params, values_end, start)
        except struct.error:
            raise ValueError(cut) from None
        if end > len(params):
            raise ValueError(cut)
        if step == 0:
            break
        if body - 2 + step != end:
            raise ValueError(f"{path}: broken parameter section: the record at byte {start + pos} ends at byte "
                             f"{start + end} but points to byte {start + body - 2 + step} as the next")
        pos = end
    points, _, first, last = struct.unpack_from("<4H", head, 2)
    (data_start,) = struct.unpack_from("<H", head, 16)
    if last < first:
        raise ValueError(f"{path}: its header's last frame {last} is before its first {first}")
    # ezc3d sizes its buffers from the rate (a NaN one makes it fail deep inside); 0 means "the header's".
    rate = {groups.get(g): v for (g, n), v in floats.items() if n == "RATE"}.get("POINT", 1.0)
    if not np.isfinite(rate) or rate < 0:
        raise ValueError(f"{path}: POINT:RATE is {rate}: the frame rate must be positive")
    return dict(points=points, frames=last - first + 1, data_start=data_start)


def _c3d_length(path, params, at, start):
    """A description's length byte; ezc3d reads it signed, and a negative one as gigabytes."""
    (n,) = struct.unpack_from("<b", params, at)
    if n < 0:
        raise ValueError(f"{path}: broken parameter section: a description length of {n} at byte {start + at}")
    return n


def read_c3d(path, markers_only=True):
    """Read marker trajectories and events from a C3D file.

    The file is checked before ``ezc3d`` reads it (a directory, a file cut
    inside its parameter section or a broken parameter chain would hang or
    crash ezc3d) and after (a header that disagrees with the parameters, fewer
    frames than the header promises, events outside the frames, coordinates
    that are not finite or beyond :data:`MAX_METRES`): each is a ValueError
    naming the file, never partial data.

    Parameters
    ----------
    path : str or Path
    markers_only : bool
        Drop the points a modelling package stored as angles, forces, moments
        or powers (the labels listed in POINT:ANGLES, FORCES, MOMENTS, POWERS):
        they are not positions.

    Returns
    -------
    Recording
        ``positions`` (n_frames, n_markers, 3) in metres, NaN where the
        residual is negative (the C3D mark of an invalid sample).

    Raises
    ------
    ValueError
        If the file is missing, not a C3D file, truncated or inconsistent.

    Examples
    --------
    >>> rec = read_c3d("walk.c3d")                      # doctest: +SKIP
    >>> strikes = rec.events[rec.events["label"] == "Foot Strike"]["frame"]  # doctest: +SKIP
    """
    path = _check_file(path)
    try:
        import ezc3d  # imported here so that the synthetic data need no compiled reader
    except ImportError:
        import platform
        raise ImportError(f"reading {path} needs ezc3d, which is not installed; it publishes no wheel for "
                          f"{platform.system()} on {platform.machine()} (requirements.txt leaves it out there), "
                          "so install it from source or conda-forge to read C3D files") from None
    header = _c3d_header(path)
    try:
        c3d = ezc3d.c3d(str(path))
    except (OSError, RuntimeError, ValueError, IndexError) as exc:
        raise ValueError(f"{path} is not a readable C3D file: {exc}") from None
    point = c3d["parameters"]["POINT"]
    n_points, n_frames = c3d["data"]["points"].shape[1:]
    _check_c3d_counts(path, header, c3d, n_points, n_frames)
    # Files with more than 255 points continue their labels in LABELS2, LABELS3, ...
    keys = [k for k in ["LABELS"] + [f"LABELS{i}" for i in range(2, 100)] if k in point]
    names = [s.strip() for k in keys for s in point[k]["value"]][:n_points]
    if len(names) < n_points:
        raise ValueError(f"{path} labels {len(names)} of its {n_points} points (POINT:LABELS)")
    units = [s.strip() for s in point["UNITS"]["value"]][:1] if "UNITS" in point else []
    if not units or units[0] not in UNITS:
        raise ValueError(f"{path}: POINT:UNITS {(units or [''])[0]!r} is not one of {sorted(UNITS)}")
    units = units[0]
    fps = float(point["RATE"]["value"][0])
    if not np.isfinite(fps) or fps <= 0:
        raise ValueError(f"{path}: POINT:RATE is {fps}: the frame rate must be positive")
    X = c3d["data"]["points"][:3].transpose(2, 1, 0) * _to_metres(units)
    unseen = c3d["data"]["meta_points"]["residuals"][0].T < 0
    _check_magnitude(path, X[~unseen])
    if not np.isfinite(X[~unseen]).all():
        raise ValueError(f"{path}: {np.sum(~np.isfinite(X[~unseen]))} coordinates are not finite in samples "
                         "its residuals mark as seen")
    X[unseen] = np.nan
    if markers_only:
        derived = {s.strip() for g in ("ANGLES", "FORCES", "MOMENTS", "POWERS") if g in point
                   for s in point[g]["value"]}
        keep = [i for i, n in enumerate(names) if n not in derived]
        X, names = X[:, keep], [names[i] for i in keep]
    events = _c3d_events(c3d, fps)
    outside = (events["frame"] < 0) | (events["frame"] >= n_frames)
    if outside.any():
        raise ValueError(f"{path}: {outside.sum()} of {events.size} events lie outside its {n_frames} frames "
                         f"(the first at {events['time'][outside][0]:.3f} s): a truncated or mismatched file")
    return Recording(X, fps, tuple(names), units, events=events)


def _check_c3d_counts(path, header, c3d, n_points, n_frames):
    """The header agrees with the parameters ezc3d used, and ezc3d read every frame they promise."""
    point = c3d["parameters"]["POINT"]
    used, start = int(point["USED"]["value"][0]), int(point["DATA_START"]["value"][0])
    if header["points"] != used:
        raise ValueError(f"{path}: its header says {header['points']} points per frame but POINT:USED says {used}")
    if header["data_start"] != start:
        raise ValueError(f"{path}: its header puts the data start at block {header['data_start']} but "
                         f"POINT:DATA_START says {start}")
    # ezc3d reads up to the end of the file and sets POINT:FRAMES to what it read, so the
    # header's frame numbers are the promise (16-bit: a longer file holds more, never fewer).
    promised = header["frames"]
    if n_frames < promised:
        raise ValueError(f"{path} is truncated: its header promises {promised} frames, the file holds {n_frames}")


def _c3d_events(c3d, fps):
    ev = c3d["parameters"].get("EVENT", {})
    n = int(ev["USED"]["value"][0]) if "USED" in ev else 0
    if n == 0:
        return np.zeros(0, EVENT_DTYPE)
    minutes, seconds = np.asarray(ev["TIMES"]["value"], float)[:, :n]
    # Event times count from the capture's start; the file's first frame is
    # header first_frame (0-based) frames after it. Rounded to 1 µs: the file
    # stores them in single precision.
    time = np.round(60.0 * minutes + seconds - c3d["header"]["points"]["first_frame"] / fps, 6)
    contexts = ev["CONTEXTS"]["value"][:n] if "CONTEXTS" in ev else [""] * n
    out = np.zeros(n, EVENT_DTYPE)
    out["label"] = [s.strip() for s in ev["LABELS"]["value"][:n]]
    out["context"] = [s.strip() for s in contexts]
    out["time"] = time
    out["frame"] = np.rint(time * fps)
    return np.sort(out, order=["time", "context", "label"])


# ---------------------------------------------------------------- BVH
def read_bvh(path, units="cm", end_sites=False):
    """Read a BVH file and compute joint world positions by forward kinematics.

    Each joint's rotation is the product of its rotation channels in the order
    the file lists them (``Zrotation Xrotation Yrotation`` is R_z R_x R_y,
    applied to column vectors), and its world transform is its parent's times
    (translation by OFFSET, then that rotation). Position channels, where a
    joint has them (usually the root's six channels), replace its OFFSET: the
    OFFSET is then the rest position, which is how exporters write it.

    Parameters
    ----------
    path : str or Path
    units : {"cm", "mm", "m", "in"}
        The file's length unit (BVH does not record it; centimetres are the
        commonest). Positions are returned in metres.
    end_sites : bool
        Also return the End Sites (named ``<parent>_end``).

    Returns
    -------
    Recording
        ``positions`` (n_frames, n_joints, 3) in metres in the file's axes
        (BVH is usually y-up: pass ``up="y"`` to :func:`from_positions`),
        ``parents`` (n_joints,). ``fps`` is 1 / Frame Time, which files round
        (0.033333 s gives 30.0003).

    Raises
    ------
    ValueError
        If the file is missing or not text, or its hierarchy or MOTION
        section is malformed; the message names the file and the line. Every
        row must hold exactly the channels the hierarchy declares, as many
        rows as 'Frames:' says, all finite.
    """
    scale = _to_metres(units)
    path = _check_file(path)
    try:
        lines = path.read_text().splitlines()
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path} is not a BVH file (it is not text: {exc.reason} at byte {exc.start})") from None
    # The hierarchy ends at the line that is the keyword MOTION alone: a joint
    # named "MOTIONsensor" (or "MOTION") must not end it.
    motion = next((i for i, line in enumerate(lines) if line.strip() == "MOTION"), None)
    if motion is None or not any(line.split()[:1] == ["ROOT"] for line in lines[:motion]):
        raise ValueError(f"{path} is not a BVH file (no ROOT or no MOTION section)")
    names, parents, offsets, channels, is_end = _bvh_hierarchy(path, lines[:motion])
    n_channels = sum(len(c) for c in channels)
    n_frames, frame_time, values = _bvh_motion(path, lines, motion, n_channels)
    P, R = np.zeros((n_frames, len(names), 3)), [None] * len(names)
    start = 0
    for j, chans in enumerate(channels):
        cols = values[:, start:start + len(chans)]
        start += len(chans)
        rot = [k for k, c in enumerate(chans) if c.lower().endswith("rotation")]
        local = (Rotation.from_euler("".join(chans[k][0].upper() for k in rot), cols[:, rot], degrees=True)
                 if rot else Rotation.identity(n_frames))
        t = np.tile(offsets[j] * scale, (n_frames, 1))
        for k, c in enumerate(chans):
            if c.lower().endswith("position"):
                t[:, "xyz".index(c[0].lower())] = cols[:, k] * scale
        p = parents[j]
        P[:, j], R[j] = (t, local) if p < 0 else (P[:, p] + R[p].apply(t), R[p] * local)
    _check_magnitude(path, P)
    parents = np.array(parents)
    keep = ~np.array(is_end) | end_sites
    new_index = np.cumsum(keep) - 1
    return Recording(P[:, keep], 1.0 / frame_time, tuple(n for n, k in zip(names, keep) if k), units,
                     np.where(parents[keep] < 0, -1, new_index[parents[keep]]))


BVH_CHANNELS = {f"{axis}{kind}" for axis in "xyz" for kind in ("position", "rotation")}


def _bvh_hierarchy(path, lines):
    """Joints from the HIERARCHY lines: names, parents, OFFSETs, channel names and which are End Sites."""
    # ``pending``: a joint is declared and its "{" not yet seen.
    names, parents, offsets, channels, is_end, stack, pending = [], [], [], [], [], [], False
    for no, line in enumerate(lines, 1):
        words = line.split()
        key, args = (words[0], [w for w in words[1:] if w not in "{}"]) if words else ("", [])
        if key in ("ROOT", "JOINT", "End"):
            if not args:
                raise ValueError(f"{path}: line {no}: {key} needs a name")
            if key != "ROOT" and not stack:
                raise ValueError(f"{path}: line {no}: {key} {args[0]} is outside any ROOT")
            names.append(f"{names[stack[-1]]}_end" if key == "End" else " ".join(args))
            is_end.append(key == "End")
            parents.append(stack[-1] if stack else -1)
            offsets.append(np.zeros(3))
            channels.append(())
            pending = True
        elif key == "OFFSET" and stack:
            try:
                offsets[stack[-1]] = np.array([float(w) for w in args])
            except ValueError:
                offsets[stack[-1]] = np.zeros(0)
            if offsets[stack[-1]].shape != (3,) or not np.isfinite(offsets[stack[-1]]).all():
                raise ValueError(f"{path}: line {no}: OFFSET needs three finite numbers, got {' '.join(args)!r}")
        elif key == "CHANNELS" and stack:
            if not args or not args[0].isdigit():
                raise ValueError(f"{path}: line {no}: CHANNELS needs a count, got {' '.join(args)!r}")
            if int(args[0]) != len(args) - 1:
                raise ValueError(f"{path}: line {no}: CHANNELS {args[0]} lists {len(args) - 1} channels")
            unknown = [c for c in args[1:] if c.lower() not in BVH_CHANNELS]
            if unknown:
                raise ValueError(f"{path}: line {no}: unknown channel {unknown[0]!r}")
            channels[stack[-1]] = tuple(args[1:])
        elif key not in ("HIERARCHY", "{", "}", ""):
            raise ValueError(f"{path}: line {no}: unexpected {key!r} in the HIERARCHY section")
        for w in words:
            if w == "{":
                if not pending:
                    raise ValueError(f"{path}: line {no}: unbalanced braces (a '{{' that opens no joint)")
                stack.append(len(names) - 1)
                pending = False
            elif w == "}":
                if not stack:
                    raise ValueError(f"{path}: line {no}: unbalanced braces (a '}}' that closes nothing)")
                stack.pop()
    if stack or pending:
        raise ValueError(f"{path}: unbalanced braces ({len(stack)} joints still open at MOTION)")
    joints = [n for n, end in zip(names, is_end) if not end]
    twice = sorted({n for n in joints if joints.count(n) > 1})
    if twice:
        raise ValueError(f"{path}: joint name {twice[0]!r} appears twice")
    return names, parents, offsets, channels, is_end


def _bvh_motion(path, lines, motion, n_channels):
    """Frames, Frame Time and the values (n_frames, n_channels) of the MOTION section after line ``motion``."""
    rest = [(no, line) for no, line in enumerate(lines[motion + 1:], motion + 2) if line.strip()]
    fields = [line.partition(":") for _, line in rest[:2]]
    fields = [(" ".join(key.split()), value.split()) for key, _, value in fields]
    if not fields or fields[0][0] != "Frames":
        raise ValueError(f"{path}: no 'Frames:' line after MOTION")
    if len(fields[0][1]) != 1 or not fields[0][1][0].isdigit():
        raise ValueError(f"{path}: 'Frames:' must be followed by a whole number, got {' '.join(fields[0][1])!r}")
    n_frames = int(fields[0][1][0])
    if len(fields) < 2 or fields[1][0] != "Frame Time":
        raise ValueError(f"{path}: no 'Frame Time:' line after 'Frames:'")
    if len(fields[1][1]) != 1 or not _is_number(fields[1][1][0]):
        raise ValueError(f"{path}: Frame Time must be a number, got {' '.join(fields[1][1])!r}")
    frame_time = float(fields[1][1][0])
    if not frame_time > 0 or not np.isfinite(frame_time):
        raise ValueError(f"{path}: Frame Time must be positive, got {frame_time}")
    if n_frames == 0:
        raise ValueError(f"{path} has no frames ('Frames: 0')")
    rows = [(no, line.split()) for no, line in rest[2:]]
    for no, words in rows:
        if len(words) != n_channels:
            raise ValueError(f"{path}: line {no} has {len(words)} numbers, not the {n_channels} channels "
                             "its hierarchy declares")
    if len(rows) != n_frames:
        raise ValueError(f"{path}{' is truncated' if len(rows) < n_frames else ''}: 'Frames: {n_frames}' but "
                         f"{len(rows)} rows of numbers")
    try:
        values = np.array([w for _, words in rows for w in words], float)
    except ValueError:
        no, w = next((no, w) for no, words in rows for w in words if not _is_number(w))
        raise ValueError(f"{path}: line {no}: {w!r} is not a number") from None
    values = values.reshape(n_frames, n_channels)
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        (row, col), = bad[:1]
        raise ValueError(f"{path}: line {rows[row][0]}: value {col + 1} is {values[row, col]}, not finite")
    return n_frames, frame_time, values


def _is_number(word):
    try:
        np.float64(word)
        return True
    except ValueError:
        return False


# ---------------------------------------------------- positions to C_t
def _check_positions(P, name="P"):
    """Point trajectories, shape (n_frames, n_points, 3), NaN allowed but not everywhere."""
    P = check_array(P, name, ndim=3, finite=False)
    if P.shape[0] == 0 or P.shape[1] == 0:
        raise ValueError(f"{name} is empty: got shape {P.shape}")
    if P.shape[2] != 3:
        raise ValueError(f"{name} must have shape (n_frames, n_points, 3), got {P.shape}")
    if np.isinf(P).any():
        raise ValueError(f"{name} contains infinite values (use NaN for a missing marker)")
    if np.isnan(P).all():
        raise ValueError(f"{name} is all NaN: no point was observed")
    return P


def fill_gaps(X, name="X"):
    """Fill occlusion gaps (NaN) in marker trajectories.

    Each coordinate of each marker is interpolated over time by a cubic spline
    through its observed frames (the "spline fill" of capture software). A
    shape-preserving interpolant (PCHIP) was tried first and rejected: it
    cannot put a peak inside a gap, and a wrist is often occluded at the
    top of its movement. Gaps at the start or end take the nearest observed value.

    Parameters
    ----------
    X : ndarray, shape (n_frames, n_markers, 3)
    name : str
        What to call ``X`` in an error message.

    Returns
    -------
    ndarray of the same shape, without NaN.
    """
    X = check_array(X, name, ndim=3, finite=False)
    out = X.copy()
    t = np.arange(X.shape[0])
    for m in range(X.shape[1]):
        ok = np.all(np.isfinite(X[:, m]), axis=1)
        if ok.all():
            continue
        if ok.sum() < 2:
            raise ValueError(f"{name}: marker {m} is observed in fewer than two frames: cannot fill its gaps")
        inside = (t >= t[ok][0]) & (t <= t[ok][-1])
        interp = CubicSpline(t[ok], X[ok, m], axis=0)
        out[inside & ~ok, m] = interp(t[inside & ~ok])
        out[t < t[ok][0], m] = X[t[ok][0], m]
        out[t > t[ok][-1], m] = X[t[ok][-1], m]
    return out


def resample(X, fps, target_fps):
    """Resample trajectories to ``target_fps`` by a cubic spline through every frame.

    Parameters
    ----------
    X : ndarray, shape (n_frames, ...)
        Without NaN (fill the gaps first).
    fps, target_fps : float
        Frame rates in and out, both positive.

    Returns
    -------
    ndarray, shape (n_out, ...)
        Frames at times 0, 1/target_fps, ... up to the last input frame's time.
    """
    X = check_array(X, "X")
    fps, target_fps = _positive(fps, "fps"), _positive(target_fps, "target_fps")
    n_out = int(np.floor((X.shape[0] - 1) * target_fps / fps + 1e-9)) + 1
    if X.shape[0] < 2:
        return X.copy()
    return CubicSpline(np.arange(X.shape[0]) / fps, X, axis=0)(np.arange(n_out) / target_fps)


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def object_centred(X, centre=None, across=None, facing="sequence"):
    """Move points into the performer's own frame: centre at the origin, facing +y.

    Parameters
    ----------
    X : ndarray, shape (n_frames, n_points, 3)
        Positions with z up, without NaN.
    centre : sequence of int, optional
        Points whose mean is the origin of each frame (the pelvis: for
        example the two hip markers). Default: the mean of all points.
    across : (int, int), optional
        A left and a right point (the hips): the direction from left to right
        is turned onto +x, so the performer faces +y. Default: no rotation.
        They must be apart in the horizontal plane (at least
        :data:`MIN_ACROSS`), on average or, with ``facing="frame"``, in every frame.
    facing : {"sequence", "frame"}
        One rotation about the vertical for the whole sequence, from the mean
        left-to-right direction (keeps the performer's own turning, e.g. a
        trunk twist, and removes only where they happened to face), or one
        per frame (also removes turning while walking about).

    Returns
    -------
    ndarray, shape (n_frames, n_points, 3)
    """
    X = check_array(X, "X", ndim=3)
    if facing not in ("sequence", "frame"):
        raise ValueError(f"facing must be 'sequence' or 'frame', got {facing!r}")
    idx = np.arange(X.shape[1]) if centre is None else check_index_array(centre, "centre", X.shape[1])
    if idx.size == 0:
        raise ValueError("centre is empty: give at least one point index")
    out = X - X[:, idx].mean(axis=1)[:, None, :]
    if across is None:
        return out
    across = check_index_array(across, "across", X.shape[1])
    if across.shape != (2,):
        raise ValueError(f"across must be two point indices (left, right), got {across.tolist()}")
    left, right = across
    if left == right:
        raise ValueError(f"across must be two different points (left, right), got {across.tolist()}")
    v = X[:, right] - X[:, left]
    if facing == "sequence":
        v = v.mean(axis=0)
    # Points (nearly) one above the other give no facing direction: arctan2(0, 0) would silently not turn.
    flat = np.flatnonzero(np.atleast_1d(np.hypot(v[..., 0], v[..., 1]) < MIN_ACROSS))
    if flat.size:
        where = "" if facing == "sequence" else f" in frame {flat[0]}"
        raise ValueError(f"across: points {left} and {right} coincide in the horizontal plane{where} "
                         f"(closer than {MIN_ACROSS:g} m): they give no facing direction")
    R = _rz(-np.arctan2(v[..., 1], v[..., 0]))
    return np.einsum("ij,nmj->nmi" if facing == "sequence" else "nij,nmj->nmi", R, out)


def to_configuration(X_obj, scale=SCALE):
    """C_t in [0, 1]^(3J): object-centred positions divided by ``scale`` (metres), plus ½.

    Parameters
    ----------
    X_obj : ndarray, shape (n_frames, n_points, 3)
        Object-centred positions in metres.
    scale : float
        The length mapped onto [0, 1] (default :data:`SCALE`).

    Returns
    -------
    C : ndarray, shape (n_frames, 3 * n_points)

    Raises
    ------
    ValueError
        If a point lies more than ``scale / 2`` from the centre, or ``X_obj``
        is not finite or not (n_frames, n_points, 3).
    TypeError
        If ``X_obj`` is not an array of real numbers.
    """
    scale = _positive(scale, "scale")
    if check_array(X_obj, "X_obj", ndim=3).shape[2] != 3:
        raise ValueError(f"X_obj must have shape (n_frames, n_points, 3), got {np.shape(X_obj)}")
    X_obj = np.asarray(X_obj)
    C = (X_obj / scale + 0.5).reshape(X_obj.shape[0], -1)
    if C.size and (C.min() < 0.0 or C.max() > 1.0):
        raise ValueError(f"a point lies {np.abs(X_obj).max():.3f} m from the centre, beyond scale / 2 = "
                         f"{scale / 2:g} m: check the units or give a larger scale")
    return C


def from_configuration(C, scale=SCALE):
    """Object-centred positions (m), shape (..., J, 3), from configuration vectors (..., 3J)."""
    C = check_array(C, "C", finite=False)
    if C.ndim == 0 or C.shape[-1] % 3:
        raise ValueError(f"C must have a last axis of length 3 * n_points, got shape {C.shape}")
    return (C.reshape(*C.shape[:-1], C.shape[-1] // 3, 3) - 0.5) * scale


def from_positions(P, fps, target_fps=None, centre=None, across=None, facing="sequence", up="z",
                   scale=SCALE):
    """Configuration vectors C_t from recorded point trajectories.

    Gaps are filled (:func:`fill_gaps`), the frames resampled if asked
    (:func:`resample`), the points moved to object-centred coordinates
    (:func:`object_centred`) and divided by a fixed ``scale``
    (:func:`to_configuration`), exactly as the synthetic markers are.

    Parameters
    ----------
    P : ndarray, shape (n_frames, n_points, 3)
        Positions in metres, NaN where a point was not seen.
    fps : float
        Frame rate of ``P``.
    target_fps : float, optional
        Resample to this frame rate.
    centre, across, facing
        See :func:`object_centred` (default: centred on the mean of all
        points, not rotated).
    up : {"z", "y"}
        The vertical axis of ``P``; "y" (BVH's usual) is turned onto z.
    scale : float
        Metres mapped onto [0, 1] (default :data:`SCALE`, the synthetic markers').

    Returns
    -------
    C : ndarray, shape (n_out, 3 * n_points)
        Every value in [0, 1]; ``n_out`` is ``n_frames`` unless resampled.

    Examples
    --------
    >>> import numpy as np
    >>> P = np.array([[[0.0, 0.0, 1.0], [0.2, 0.0, 1.0]], [[0.1, 0.0, 1.0], [np.nan] * 3],
    ...               [[0.2, 0.0, 1.0], [0.4, 0.0, 1.0]]])
    >>> from_positions(P, fps=50, centre=[0]).round(3)
    array([[0.5  , 0.5  , 0.5  , 0.571, 0.5  , 0.5  ],
           [0.5  , 0.5  , 0.5  , 0.571, 0.5  , 0.5  ],
           [0.5  , 0.5  , 0.5  , 0.571, 0.5  , 0.5  ]])
    """
    P = _check_positions(P)
    fps = _positive(fps, "fps")
    if up not in ("z", "y"):
        raise ValueError(f"up must be 'z' or 'y', got {up!r}")
    X = fill_gaps(P, "P")
    if target_fps is not None:
        X = resample(X, fps, target_fps)
    if up == "y":  # a quarter turn about x: y becomes z, z becomes -y
        X = X[..., [0, 2, 1]] * np.array([1.0, -1.0, 1.0])
    return to_configuration(object_centred(X, centre, across, facing), scale)
