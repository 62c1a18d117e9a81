"""Convert public real RGB-D tabletop frames into the layout of ``examples/captures/``.

These are a *held-out* set for measuring perception on real captures: no workspace mask and no
camera pose is made for them (use ``hgc predict --camera-pose auto`` and no ``--workspace-mask``).

Each capture gets, in ``data/captures-heldout/<name>/`` (always; ``data/`` is git-ignored) and in
``examples/captures-heldout/<name>/`` (only where the source's licence permits redistribution:
Apache-2.0, MIT, BSD, CC-BY):

- ``color.jpg``: the colour image, JPEG quality 90;
- ``depth.png``: 16-bit PNG, millimetres, 0 = no depth, registered to ``color.jpg`` (same size);
- ``intrinsics.json``: ``{fx, fy, cx, cy, width, height}`` in pixels of the depth (= colour) image;
- ``LICENSE``: the source repository's licence file, byte for byte;
- ``SOURCE.md``: repository, commit, original paths, licence, sensor, conversion, depth statistics,
  the registration check and the objects on the table (counted by hand on the colour image; the
  lists live in ``SCENES`` below).

Sources (public GitHub repositories, read from bare git directories such as the ones the
session's ``fetch`` tool writes, ``<mirror>/<owner>+<name>/repo``; every file is read at the
pinned commit in ``REPOS``):

- ``Shreeyak/cleargrasp`` (Apache-2.0): ``data/sample_dataset/real-val/d435/000000153-*`` (the one
  sample frame not already in ``examples/captures/``); depth is an OpenEXR (ZIP-compressed half
  floats, metres; decoded here with numpy + zlib, no OpenEXR library needed).
- ``graspnet/graspnet-baseline`` (non-commercial research licence): ``doc/example_data``; depth
  PNG / ``factor_depth`` (= 1000) = metres.
- ``NVlabs/UnseenObjectClustering`` (NVIDIA Source Code License, non-commercial): ``data/demo``,
  nine RealSense frames; depth PNG in mm.
- ``BerkeleyAutomation/gqcnn`` (UC Regents, educational/research/not-for-profit):
  ``data/examples/clutter/primesense``, five overhead PrimeSense frames; depth ``.npy`` in metres.

Run from the repository root (about 15 s on 2 cores)::

    python examples/captures-heldout/convert.py --mirror /work/.mirror [--only NAME ...]

``--files DIR`` instead reads the same relative paths from ``DIR/<owner>+<name>/<path>`` (files
extracted by hand, e.g. with ``git --git-dir=... show COMMIT:path > file``).
"""

from __future__ import annotations

import argparse
import io
import json
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
from PIL import Image
from scipy import ndimage

ROOT = Path(__file__).resolve().parents[2]
OUT_DATA = ROOT / "data" / "captures-heldout"
OUT_EXAMPLES = ROOT / "examples" / "captures-heldout"

# repository -> (commit read, licence file, licence name, redistributable under Apache/MIT/BSD/CC-BY)
REPOS = {
    "Shreeyak/cleargrasp": ("0688647e49380139e440bacbe8562132bb2afbd7", "LICENSE", "Apache License 2.0", True),
    "graspnet/graspnet-baseline": (
        "280c215129f759ed8649cb4e89fc5dfee55f4f80",
        "LICENSE",
        "GRASPNET-BASELINE Software License Agreement: academic or "
        "non-profit, non-commercial research use only; no redistribution",
        False,
    ),
    "NVlabs/UnseenObjectClustering": (
        "f5a00c78f61eff70a2477ab77475c12ef821d739",
        "LICENSE.md",
        "NVIDIA Source Code License (non-commercial: research or evaluation only)",
        False,
    ),
    "BerkeleyAutomation/gqcnn": (
        "499a609fe9dfb074bdfb6c4e6e33667ea50f4c21",
        "LICENSE",
        "UC Regents licence: educational, research and not-for-profit use only",
        False,
    ),
}


# ----------------------------------------------------------------------------------------------
# The scenes: which files, how to read them, what is on the table (counted by hand on color.jpg)
# ----------------------------------------------------------------------------------------------


def _ucn(i: int, objects: list[str], structures: str, notes: str = "") -> dict:
    return {
        "repo": "NVlabs/UnseenObjectClustering",
        "color": f"data/demo/{i:06d}-color.png",
        "depth": f"data/demo/{i:06d}-depth.png",
        "intrinsics": "data/demo/camera_params.json",
        "kind": "ucn",
        "sensor": (
            "Intel RealSense (the repository's real-world pipeline is "
            "`roslaunch realsense2_camera rs_aligned_depth.launch`, i.e. depth aligned to "
            "colour); 640 x 480; model not named"
        ),
        "objects": objects,
        "structures": structures,
        "notes": notes,
    }


def _gqcnn(i: int, objects: list[str], notes: str = "") -> dict:
    return {
        "repo": "BerkeleyAutomation/gqcnn",
        "color": f"data/examples/clutter/primesense/color_{i}.png",
        "depth": f"data/examples/clutter/primesense/depth_{i}.npy",
        "intrinsics": "data/calib/primesense/primesense.intr",
        "kind": "gqcnn",
        "sensor": (
            "PrimeSense (Carmine-class) structured-light camera, overhead "
            "(`primesense.intr` frame `primesense_overhead`), 640 x 480; the intrinsics are "
            "the nominal fx = fy = 525, cx = 319.5, cy = 239.5"
        ),
        "objects": objects,
        "structures": (
            'a bright green foam board on the work surface (the "table" the objects '
            "lie on); the two arms of an ABB YuMi robot along the bottom edge (grey, "
            "close to the camera); beyond the board: bins of toys at the left, a shelf "
            "/ cabinet and a box at the top, a metal rack."
        ),
        "notes": (
            "The depth holds no missing pixels: it was in-painted in the source (the stereo "
            "shadows and edges are smooth fills), so holes and shadow artefacts of a raw "
            "PrimeSense frame are absent, and it is clipped to the same 0.538-0.817 m in all five "
            "frames (the robot arms near the camera sit at the near bound). The depth edges "
            "sit a few pixels (2-8, mostly vertical) off the colour edges: the colour is "
            "registered only roughly. " + notes
        ),
    }


SCENES: dict[str, dict] = {
    "cleargrasp-real-153": {
        "repo": "Shreeyak/cleargrasp",
        "color": "data/sample_dataset/real-val/d435/000000153-opaque-rgb-img.jpg",
        "depth": "data/sample_dataset/real-val/d435/000000153-opaque-depth-img.exr",
        "intrinsics": "data/sample_dataset/real-val/d435/camera_intrinsics.yaml",
        "kind": "cleargrasp",
        "sensor": "Intel RealSense D435, 1280 x 720 (camera_intrinsics.yaml: camera_name 'D435')",
        "objects": [
            "spray-painted square bottle (dark grey), lying, front",
            "spray-painted square bottle (beige), lying, touching / leaning on the front one",
            "spray-painted square bottle (dark grey), lying, behind",
            "grey spray-painted object cut off by the top-right corner of the image "
            "(only its side is in view; at the far edge of the table)",
        ],
        "structures": (
            "the table under a white cloth filling the whole image (textureless: "
            "the depth has blotchy holes all over it); nothing else is in view - the "
            "top band beyond the far edge has no depth."
        ),
        "registration_note": (
            "Too few depth jumps for the edge check: the objects are ringed by "
            "missing depth. Checked by eye instead: the pixels more than 12 mm "
            "above a RANSAC plane of the depth fall on the three bottles of the "
            "colour image (within a few pixels)."
        ),
        "notes": (
            'This is the "opaque" frame of a ClearGrasp real validation pair: the '
            "transparent objects were replaced in place by spray-painted copies so that the "
            "depth camera sees them. Same lab, table and camera as the three captures in "
            "examples/captures/ (frames 080, 123, 130), so it is held out from the masks and "
            "poses made there but not an independent setting."
        ),
    },
    "graspnet-baseline-example": {
        "repo": "graspnet/graspnet-baseline",
        "color": "doc/example_data/color.png",
        "depth": "doc/example_data/depth.png",
        "intrinsics": "doc/example_data/meta.mat",
        "kind": "graspnet",
        "sensor": (
            "Intel RealSense, 1280 x 720: the repository does not name it; meta.mat's "
            "intrinsic_matrix (fx 631.55, fy 631.21, cx 638.43, cy 366.50) is that of "
            "GraspNet-1Billion's RealSense D435 camera, and meta.mat carries that dataset's "
            "object poses (cls_indexes 1, 3, 6, 9, 23, 27, 52, 62, 39)"
        ),
        "objects": [
            "white cylindrical bottle, lying",
            "banana",
            "grey toy rhinoceros, lying",
            "small blue peg-shaped toy part (about 3 cm across)",
            "blue cup / toy bowl, upright",
            "white plastic bottle with red cap, lying",
            "Campbell's tomato soup can, lying",
            "orange-and-black cordless drill, lying",
            "Cheez-It box standing on its long narrow side (tall: its top is the nearest "
            "surface to the camera in the frame), against the robot's base",
        ],
        "structures": (
            "the robot: an aluminium extrusion frame / mount plate with bolt holes "
            "filling the right third of the image, raised above the table, with the "
            "grey cylindrical first link of a UR-style arm (cyan light ring) lying over "
            "it and a clear tube / cable hanging from it; the green table cloth; the "
            "wooden floor at the bottom right corner; the table's white edge at the "
            "bottom left corner; a small white speck on the cloth near the top (not an "
            "object)."
        ),
        "notes": (
            "Top-down view from about 0.45 m. meta.mat also holds the GraspNet object poses "
            "(not used). The repository's own workspace_mask.png is not copied: this set is "
            "measured without masks."
        ),
    },
    "ucn-demo-000000": _ucn(
        0,
        [
            "yellow mustard bottle, upright",
            "orange cordless drill, standing",
            "dark-blue mug",
            "white mug",
            "small black-and-green Pringles-type can (short canister)",
            "tin of meat (Spam-type, gold lid), upright",
            "Cheez-It box, upright (tall box)",
            "Campbell's tomato soup can, upright",
            "teal bowl",
            "white bowl",
        ],
        "a long wooden table seen obliquely from its end; beyond its far edge the floor (grey "
        "concrete) with a red hand truck and a wooden pallet at the top; a wide band of missing "
        "depth along the left edge (the depth camera's border).",
    ),
    "ucn-demo-000001": _ucn(
        1,
        [
            "yellow mustard bottle, upright",
            "orange cordless drill, standing",
            "dark-blue mug",
            "white mug",
            "small black-and-green Pringles-type can",
            "tin of meat, upright",
            "Cheez-It box, upright (tall box)",
            "Campbell's soup can, upright (behind, left)",
            "teal bowl",
            "white bowl",
        ],
        "the same wooden table as ucn-demo-000000; floor, a red hand truck, a pallet and a "
        "person's legs beyond the far edge; missing-depth band along the left edge.",
    ),
    "ucn-demo-000002": _ucn(
        2,
        [
            "Cheez-It box, upright (tall box, at the far edge)",
            "yellow mustard bottle, upright",
            "Campbell's soup can STACKED on the tin of meat",
            "tin of meat (under the soup can)",
            "orange cordless drill, lying",
            "dark-blue mug",
            "teal bowl",
            "small Pringles-type can standing INSIDE the teal bowl",
            "white bowl",
        ],
        "the wooden table filling the view; at the top a strip of floor and a red hand truck; "
        "missing-depth band along the left edge.",
    ),
    "ucn-demo-000003": _ucn(
        3,
        [
            "Cheez-It box, upright (tall box)",
            "yellow mustard bottle, upright",
            "Campbell's soup can STACKED on the tin of meat",
            "tin of meat (under the soup can)",
            "orange cordless drill, lying",
            "dark-blue mug",
            "teal bowl",
            "small Pringles-type can standing INSIDE the teal bowl",
            "white bowl",
            "blue water bottle with loop lid, upright (tall, translucent: its depth is partly missing)",
        ],
        "as ucn-demo-000002 (a person's hand at the top left).",
    ),
    "ucn-demo-000004": _ucn(
        4,
        [
            "Clorox wipes canister, upright (tall canister, about 20 cm)",
            "Kroger cashews can, upright",
            "purple plastic cup, upright",
            "yellow toy brick (three studs), lying",
        ],
        "a round dark-grey side table; around it a teal armchair, the carpeted floor, a "
        "flight case at the top left, a chair leg / purple stool at the left edge, a cable / "
        "tripod foot at the right.",
    ),
    "ucn-demo-000005": _ucn(
        5,
        [
            "black coffee bag (flat, dark)",
            "red-lidded food container, small",
            "red-lidded food container with light-blue base, large",
        ],
        "a small wooden coffee table seen obliquely, its legs; carpeted floor around it (in "
        "depth: the floor is in range all around, below the table), chair feet at the top.",
    ),
    "ucn-demo-000006": _ucn(
        6,
        [
            "Clorox wipes canister, upright (tall canister)",
            "R2-D2 tin, upright, STANDING ON the red food container",
            "red-lidded food container (under R2-D2)",
            "whiteboard eraser (black/green) lying ON the red container, beside R2-D2",
            "purple cup, upright (behind)",
            "purple cup, upright (front)",
            "yellow toy brick, standing on its end",
            "large red-lidded container with light-blue base",
            "light-green mug with a blue marker standing IN it",
            "black coffee bag (dark, flat)",
            "black marker lying (thin)",
            "green marker lying (thin)",
        ],
        "the small wooden coffee table, tilted in view; carpeted floor all around (in range of "
        "the depth below the table's edges).",
        notes="The marker in the mug is counted with the mug; 12 objects.",
    ),
    "ucn-demo-000007": _ucn(
        7,
        [
            "light-green mug, upright",
            "purple cup, upright",
            "black marker lying (thin)",
            "blue marker standing upright (thin, about 12 cm)",
            "yellow toy brick (three studs), lying",
        ],
        "a long light-wood office table seen obliquely, most of the image bare table; beyond "
        "it: office chairs, desks and their legs, cables and a power strip on the floor, a "
        "white cart, an orange crate at the right edge; the carpeted floor at the lower right "
        "(below the table's edge) with a table foot.",
    ),
    "ucn-demo-000008": _ucn(
        8,
        [
            "Clorox wipes canister, upright (tall canister, front)",
            "teal insulated bottle, upright (tall, about 27 cm)",
            "R2-D2 tin, upright",
            "red-lidded food container (light-blue base)",
            "orange mug",
            "light-green mug",
            "purple cup",
            "small yellow block (behind the teal bottle, mostly hidden)",
            "black marker standing upright (thin)",
            "blue marker standing upright (thin)",
        ],
        "a light-wood table seen obliquely from its corner; beyond it: desks with papers, "
        "office chairs, cables, a white shelf / cart, an orange crate; the carpeted floor on "
        "both sides of the table (in range of the depth).",
    ),
    "gqcnn-primesense-clutter-0": _gqcnn(
        0,
        [
            "dark flashlight with wrist strap, lying",
            "small pill bottle with red cap, lying",
            "small white pill bottle with green label, lying",
            "dark toy shark / fish figure, lying (thin)",
            "black spring clamp, lying",
        ],
    ),
    "gqcnn-primesense-clutter-1": _gqcnn(
        1,
        [
            "brown-and-dark-green round part (stamp / cap), on its side",
            "clear bottle with green cap, lying",
            "white bottle with white cap, lying",
            "blue-and-white lotion bottle, lying",
            "small toy figure, lying (thin)",
            "grey oval item in a beige blister card (flat), lying ON the white box below",
            "white printed box / carton, flat (under the blister card)",
            "red spice jar, lying",
            "red apple (real or toy)",
        ],
        notes="Pile: objects touch; the blister card lies on the white carton.",
    ),
    "gqcnn-primesense-clutter-2": _gqcnn(
        2,
        [
            "brown plastic part (saddle / bracket shape)",
            "green ball (small)",
            "yellow carton (battery box), lying ON the clamp / tube",
            "white tube, lying",
            "thin white-and-purple packet / stick, lying",
            "black flashlight, lying",
            "black spring clamp, lying ACROSS the white tube",
            "grey toy shark, lying ON the flashlight",
            "banana",
        ],
        notes="Dense pile: several objects lie ON others (clamp over the tube, the carton on "
        "the clamp, the shark on the flashlight).",
    ),
    "gqcnn-primesense-clutter-3": _gqcnn(
        3,
        [
            "grey part: an arm with a ring at one end and a square frame at the other (top left)",
            "blue-grey pipe fitting (cross / tee)",
            "white part with mounting ears (middle)",
            "black long bracket (middle right)",
            "black wedge / angle part (right)",
            "black bracket (left)",
            "dark part, round, under the left bracket (bottom left)",
        ],
        notes=(
            "Pile of industrial parts (Dex-Net-style), all touching; dark parts against "
            "each other: the count is uncertain by one (the square frame may be a separate "
            "part from the grey arm: then 8)."
        ),
    ),
    "gqcnn-primesense-clutter-4": _gqcnn(
        4,
        [
            "teal bath sponge (puff)",
            "purple toy octopus in a blister pack on a round blue-and-yellow card (one packaged object, flat card)",
            "two small action figures, tangled (counted as one; thin limbs)",
            "striped plush tail (flat, furry)",
            "dark-grey small item under the plush",
            "red-and-yellow ball",
        ],
        notes="Pile: the plush lies across the card's edge and over the grey item.",
    ),
}

# ----------------------------------------------------------------------------------------------
# Reading sources
# ----------------------------------------------------------------------------------------------


class Source:
    """Reads ``path`` of ``repo`` at its pinned commit from a bare git dir or an extracted tree."""

    def __init__(self, mirror: Path | None, files: Path | None):
        self.mirror, self.files = mirror, files

    def read(self, repo: str, path: str) -> bytes:
        key = repo.replace("/", "+")
        if self.files is not None:
            return (self.files / key / path).read_bytes()
        git_dir = self.mirror / key / "repo"
        commit = REPOS[repo][0]
        return subprocess.run(
            ["git", f"--git-dir={git_dir}", "show", f"{commit}:{path}"], check=True, capture_output=True
        ).stdout

    def head(self, repo: str) -> str:
        if self.files is not None:
            return REPOS[repo][0]
        git_dir = self.mirror / repo.replace("/", "+") / "repo"
        return subprocess.run(
            ["git", f"--git-dir={git_dir}", "rev-parse", "HEAD"], check=True, capture_output=True, text=True
        ).stdout.strip()


def read_exr_half(data: bytes) -> dict[str, np.ndarray]:
    """Channels of a scanline OpenEXR file of HALF channels, NO or ZIP/ZIPS compression."""
    if data[:4] != b"\x76\x2f\x31\x01":
        raise ValueError("not an OpenEXR file")
    p, header = 8, {}
    while data[p] != 0:
        e = data.index(b"\0", p)
        name = data[p:e].decode()
        e2 = data.index(b"\0", e + 1)
        size = struct.unpack("<i", data[e2 + 1 : e2 + 5])[0]
        header[name] = data[e2 + 5 : e2 + 5 + size]
        p = e2 + 5 + size
    p += 1
    chans, q, raw = [], 0, header["channels"]
    while raw[q] != 0:
        e = raw.index(b"\0", q)
        ptype = struct.unpack("<i", raw[e + 1 : e + 5])[0]
        if ptype != 1:
            raise ValueError("only HALF channels are handled")
        chans.append(raw[q:e].decode())
        q = e + 17
    x0, y0, x1, y1 = struct.unpack("<4i", header["dataWindow"])
    w, h = x1 - x0 + 1, y1 - y0 + 1
    comp = header["compression"][0]
    lines = {0: 1, 2: 1, 3: 16}[comp]  # NO, ZIPS, ZIP
    n_chunks = (h + lines - 1) // lines
    offsets = struct.unpack(f"<{n_chunks}Q", data[p : p + 8 * n_chunks])
    out = {c: np.zeros((h, w), np.float16) for c in chans}
    for off in offsets:
        y, size = struct.unpack("<ii", data[off : off + 8])
        block = data[off + 8 : off + 8 + size]
        n = min(lines, y1 + 1 - y)
        if comp != 0 and size < n * w * 2 * len(chans):
            t = np.frombuffer(zlib.decompress(block), np.uint8).astype(np.int64)
            t = ((np.cumsum(t - 128) + 128) % 256).astype(np.uint8)  # undo the byte predictor
            half = (len(t) + 1) // 2
            buf = np.empty_like(t)
            buf[0::2], buf[1::2] = t[:half], t[half:]
            block = buf.tobytes()
        arr = np.frombuffer(block, "<f2").reshape(n, len(chans), w)
        for k, c in enumerate(chans):
            out[c][y - y0 : y - y0 + n] = arr[:, k]
    return out


def load_scene(src: Source, s: dict) -> tuple[np.ndarray, np.ndarray, dict, str]:
    """(colour HxWx3 uint8, depth HxW float metres with 0 = missing, intrinsics, depth note)."""
    repo, kind = s["repo"], s["kind"]
    color = np.asarray(Image.open(io.BytesIO(src.read(repo, s["color"]))).convert("RGB"))
    raw_k = src.read(repo, s["intrinsics"])
    if kind == "cleargrasp":
        ch = read_exr_half(src.read(repo, s["depth"]))
        z = ch["R"].astype(np.float64)
        same = all(np.array_equal(ch["R"], ch[c], equal_nan=True) for c in ch)
        note = (
            f"OpenEXR, ZIP-compressed HALF channels {sorted(ch)} "
            f"({'identical' if same else 'NOT identical'}); took R; metres"
        )
        k = {}
        for line in raw_k.decode().splitlines():
            if ":" in line and not line.strip().startswith("#"):
                key, val = line.split("#")[0].split(":", 1)
                k[key.strip()] = val.strip().strip("'")
        intr = {
            "fx": float(k["fx"]),
            "fy": float(k["fy"]),
            "cx": float(k["cx"]),
            "cy": float(k["cy"]),
            "width": int(k["xres"]),
            "height": int(k["yres"]),
        }
    elif kind == "graspnet":
        from scipy.io import loadmat

        meta = loadmat(io.BytesIO(raw_k))
        factor = float(meta["factor_depth"].ravel()[0])
        kk = meta["intrinsic_matrix"]
        d = np.asarray(Image.open(io.BytesIO(src.read(repo, s["depth"]))))
        z = d.astype(np.float64) / factor
        note = f"16-bit PNG ({d.dtype}); meta.mat factor_depth = {factor:g}: value / {factor:g} = m"
        intr = {
            "fx": float(kk[0, 0]),
            "fy": float(kk[1, 1]),
            "cx": float(kk[0, 2]),
            "cy": float(kk[1, 2]),
            "width": d.shape[1],
            "height": d.shape[0],
        }
    elif kind == "ucn":
        k = json.loads(raw_k)
        d = np.asarray(Image.open(io.BytesIO(src.read(repo, s["depth"]))))
        z = d.astype(np.float64) / 1000.0
        note = (
            f"16-bit PNG ({d.dtype}) in millimetres (RealSense's default depth unit; the "
            f"table lies at 0.4-1.1 m in these units, as the colour image suggests)"
        )
        intr = {
            "fx": k["fx"],
            "fy": k["fy"],
            "cx": k["x_offset"],
            "cy": k["y_offset"],
            "width": k["img_width"],
            "height": k["img_height"],
        }
    elif kind == "gqcnn":
        k = json.loads(raw_k)
        d = np.load(io.BytesIO(src.read(repo, s["depth"])))
        z = d[..., 0].astype(np.float64) if d.ndim == 3 else d.astype(np.float64)
        note = f".npy float32 {d.shape}, metres"
        intr = {
            "fx": k["_fx"],
            "fy": k["_fy"],
            "cx": k["_cx"],
            "cy": k["_cy"],
            "width": k["_width"],
            "height": k["_height"],
        }
    else:
        raise ValueError(kind)
    z = np.where(np.isfinite(z) & (z > 0), z, 0.0)
    if color.shape[:2] != z.shape or (intr["height"], intr["width"]) != z.shape:
        raise ValueError(f"sizes differ: colour {color.shape}, depth {z.shape}, intrinsics {intr}")
    return color, z, intr, note


# ----------------------------------------------------------------------------------------------
# Checks and statistics
# ----------------------------------------------------------------------------------------------


def registration_check(color: np.ndarray, z: np.ndarray, max_shift: int = 8) -> dict:
    """How well depth edges sit on colour edges, at the given alignment and shifted.

    Depth edges: valid pixels next to a jump of more than 2 cm (or 3 %) to a valid neighbour.
    Colour edges: the top 15 % of the grey image's gradient magnitude, dilated by 2 px.
    The score is the share of depth-edge pixels on a colour edge; it is computed with the depth
    edges shifted by up to ``max_shift`` px; registered depth scores best at (0, 0) or within a
    pixel or two of it.
    """
    grey = color.astype(float) @ [0.299, 0.587, 0.114]
    grey = ndimage.gaussian_filter(grey, 1.0)
    mag = np.hypot(ndimage.sobel(grey, 0), ndimage.sobel(grey, 1))
    cedge = ndimage.binary_dilation(mag > np.percentile(mag, 85), iterations=2)
    valid = z > 0
    zmax = ndimage.maximum_filter(np.where(valid, z, 0), 3)
    zmin = ndimage.minimum_filter(np.where(valid, z, np.inf), 3)
    dedge = valid & ((zmax - zmin) > np.maximum(0.02, 0.03 * z))
    ys, xs = np.nonzero(dedge)
    h, w = z.shape
    best, scores = (0, 0), {}
    for dy in range(-max_shift, max_shift + 1):
        for dx in range(-max_shift, max_shift + 1):
            yy, xx = ys + dy, xs + dx
            ok = (yy >= 0) & (yy < h) & (xx >= 0) & (xx < w)
            scores[(dy, dx)] = float(cedge[yy[ok], xx[ok]].mean()) if ok.any() else 0.0
    best = max(scores, key=scores.get)
    return {
        "score_at_0": scores[(0, 0)],
        "best_shift": best,
        "best_score": scores[best],
        "chance": float(cedge.mean()),
        "n_edges": int(dedge.sum()),
    }


def depth_stats(z: np.ndarray) -> dict:
    v = z[z > 0]
    return {
        "min": float(v.min()),
        "max": float(v.max()),
        "p1": float(np.percentile(v, 1)),
        "p50": float(np.percentile(v, 50)),
        "p99": float(np.percentile(v, 99)),
        "missing": float((z <= 0).mean()),
    }


# ----------------------------------------------------------------------------------------------
# Writing
# ----------------------------------------------------------------------------------------------


def source_md(
    name: str, s: dict, commit: str, added: str, intr: dict, note: str, st: dict, reg: dict, redistributable: bool
) -> str:
    repo = s["repo"]
    _, lic_file, lic_name, _ = REPOS[repo]
    objs = s["objects"]
    lines = [
        f"# {name}",
        "",
        "Held-out real capture: no workspace mask and no camera pose are made for it (run "
        "`hgc predict ... --camera-pose auto` without `--workspace-mask`).",
        "",
        "## Source",
        f"- Repository: https://github.com/{repo}",
        f"- Commit read: {commit}" + (f" (the files were added in {added})" if added else ""),
        "- Original files:",
        f"  - {s['color']} (colour)",
        f"  - {s['depth']} (depth)",
        f"  - {s['intrinsics']} (intrinsics)",
        f"- Sensor: {s['sensor']}.",
        "",
        "## Licence",
        f"{lic_name}. The repository's `{lic_file}` is copied verbatim as `LICENSE`.",
        (
            "Redistributable (permissive licence): this capture is also under "
            "examples/captures-heldout/. The files here are modified (converted) copies."
            if redistributable
            else "NOT redistributable under the project's rule (only Apache-2.0, MIT, BSD, CC-BY): this "
            "capture lives only in the git-ignored data/captures-heldout/, for internal "
            "non-commercial measurement; do not commit or publish it."
        ),
        "",
        "## Scene",
        f"Objects on the table ({len(objs)}, counted by hand on color.jpg):",
        *[f"{i + 1}. {o}" for i, o in enumerate(objs)],
        "",
        f"Not objects (structures in view): {s['structures']}",
        "",
    ]
    if s.get("notes"):
        lines += [f"Notes: {s['notes']}", ""]
    lines += [
        "## Conversion (examples/captures-heldout/convert.py)",
        "- color.jpg: the source colour image decoded and saved as JPEG quality 90.",
        f"- depth.png: source depth: {note}; depth_mm = round(1000 * z), NaN / non-positive -> 0, "
        "16-bit PNG. Not filtered, cropped or in-painted here.",
        f"- intrinsics.json: fx={intr['fx']:.3f}, fy={intr['fy']:.3f}, cx={intr['cx']:.3f}, "
        f"cy={intr['cy']:.3f}, {intr['width']}x{intr['height']}, from {s['intrinsics']}.",
        f"- Registration: colour and depth are the same size ({intr['width']}x{intr['height']}). "
        + (
            f"Edge check (depth jumps against colour gradients): {100 * reg['score_at_0']:.0f}% of "
            f"{reg['n_edges']} depth-edge pixels lie on a colour edge as given (chance "
            f"{100 * reg['chance']:.0f}%); the best shift within +-8 px is (dy, dx) = "
            f"{reg['best_shift']} at {100 * reg['best_score']:.0f}%."
            if reg["n_edges"] >= 200
            else f"Edge check: only {reg['n_edges']} depth-edge pixels, too few to score."
        )
        + (f" {s['registration_note']}" if s.get("registration_note") else ""),
        "",
        "## Depth statistics",
        f"- valid depth range: {st['min']:.3f} m to {st['max']:.3f} m (1st / 50th / 99th "
        f"percentile {st['p1']:.3f} / {st['p50']:.3f} / {st['p99']:.3f} m)",
        f"- missing pixels (0): {100 * st['missing']:.1f} % of the image",
        "",
    ]
    return "\n".join(lines)


def convert(name: str, src: Source) -> dict:
    s = SCENES[name]
    repo = s["repo"]
    commit, lic_file, _, redistributable = REPOS[repo]
    head = src.head(repo)
    if head != commit:
        print(f"  note: {repo} HEAD is {head}, reading the pinned {commit}")
    color, z, intr, note = load_scene(src, s)
    reg = registration_check(color, z)
    st = depth_stats(z)
    added = s.get("added", "")
    text = source_md(name, s, commit, added, intr, note, st, reg, redistributable)
    lic = src.read(repo, lic_file)
    depth_mm = np.clip(np.round(z * 1000.0), 0, 65535).astype(np.uint16)
    outs = [OUT_DATA / name] + ([OUT_EXAMPLES / name] if redistributable else [])
    for d in outs:
        d.mkdir(parents=True, exist_ok=True)
        Image.fromarray(color).save(d / "color.jpg", quality=90)
        Image.fromarray(depth_mm).save(d / "depth.png", optimize=True)
        (d / "intrinsics.json").write_text(json.dumps(intr, indent=1) + "\n")
        (d / "LICENSE").write_bytes(lic)
        (d / "SOURCE.md").write_text(text)
    print(
        f"{name}: {', '.join(str(o.relative_to(ROOT)) for o in outs)}; "
        f"depth {st['min']:.3f}-{st['max']:.3f} m, {100 * st['missing']:.1f}% missing; "
        f"edges {100 * reg['score_at_0']:.0f}% at 0, best {reg['best_shift']} "
        f"{100 * reg['best_score']:.0f}%"
    )
    return {"name": name, "stats": st, "reg": reg}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--mirror", type=Path, default=Path("/work/.mirror"), help="folder of bare git dirs <owner>+<name>/repo"
    )
    ap.add_argument(
        "--files", type=Path, default=None, help="folder of extracted files <owner>+<name>/<path> (instead of --mirror)"
    )
    ap.add_argument("--only", nargs="*", default=None, help="capture names to convert")
    a = ap.parse_args()
    src = Source(a.mirror, a.files)
    for name in a.only or list(SCENES):
        convert(name, src)


# when each source's files first appeared (git log --diff-filter=A), for SOURCE.md
for _n, _s in SCENES.items():
    _s["added"] = {
        "Shreeyak/cleargrasp": "commit 91617bb65aeb0ea0c1e176f477f1d8070161abbc, 2020-04-13",
        "graspnet/graspnet-baseline": 'commit f4c705e549197ea83cc44f69e166efd798d6c859, 2020-12-23, "add demo"',
        "NVlabs/UnseenObjectClustering": 'commit 40e4219cd02d477d8eea9d685acdf9dc90600659, 2020-12-05, "change demo"',
        "BerkeleyAutomation/gqcnn": "commit 575436f16e89cf8b2917af4a9894df531c9e64ca, 2018-11-07",
    }[_s["repo"]]

if __name__ == "__main__":
    main()
