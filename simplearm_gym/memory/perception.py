"""Perception tools (Phi): geometry from the camera matrices, calibrated colour predicates,
connected components into object proposals, appearance anchors and optical flow.

Everything here works on arrays: RGB images, depth in metres and the OpenCV camera matrices of
the observation.  Colour thresholds were measured on our rendered scene with
``scripts/calibrate_colors.py`` (HSV, OpenCV ranges: H in [0, 180), S and V in [0, 255]).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import cv2
import numpy as np

#: Calibrated predicates: (hue centre, hue half-width, min saturation, min value).
CUBE_COLORS = {"red": (0, 6, 190, 90), "green": (60, 10, 190, 90), "blue": (120, 10, 190, 90)}
FLASH_RED = (0, 6, 120, 120)
TARGET_PURPLE = (141, 8, 100, 80)  # the rings of a purple target render at H 141-142, S ~153
#: A lit target's disc covers 50-140 px in the front view near the camera but far fewer at the far
#: edge of the table, so the area floor is low; memory confirms a flash on the next frame instead.
FLASH_MIN_AREA = 16
GREY_MAX_SAT = 30  # containers, targets, robot and buttons are unsaturated; the table is S ~ 160
TABLE_HUE = (6, 16)
#: Peg ends: coloured (not grey) and clear of the table's orange and of a light-orange box
#: (H 19, S 60); our peg colours measure S 230-255, RoboMME's pastel ones S 27-121 (its lightest
#: pastels, a pale green and a lavender, S 27-38), greys S 0-15 (a lying peg stands 2 cm, a box 8 cm:
#: PEG_HEIGHT keeps them apart)
PEG_HUES = (26, 175)
PEG_MIN_SAT = 18
PEG_HEIGHT = (0.004, 0.04)  # a link lying on the table is 2 cm high
#: Orange and red ends (hues of the table and the box): their pixels stand at least this high, and
#: nothing beside them stands higher than ``PEG_TOP`` (a cube stands 4 cm, a box 8 cm)
PEG_WARM_MIN_TOP = 0.01
PEG_TOP = 0.03
PEG_HUE_SPLIT = 30  # the two ends of a peg differ by about 90 in hue; pixels this close share a colour

#: Heights (metres above the table) that separate the kinds of objects.
FLAT_MAX = 0.012  # targets, flashes and highlight discs lie flat
CUBE_HEIGHT = (0.008, 0.06)
CONTAINER_HEIGHT = (0.042, 0.09)  # the container's roof and handle; a button's cap tops out at 0.033
BLOCK_HEIGHT = (0.012, 0.05)  # anything low that stands off the table, whatever its colour
#: Flat or standing, whatever the renderer's sizes: an object whose top stands lower than this
#: fraction of its width lies flat (a disc, a ring, a lit target: ours are 5 mm tall and 5 cm wide,
#: RoboMME's red flash discs 2 cm tall and 4 cm wide), a cube stands as tall as it is wide.
STANDING_RATIO = 0.85
#: A box this little pale and this much purple shows no target's rings (see :func:`_solid_purple`)
SOLID_MAX_PALE = 0.05
SOLID_MIN_PURPLE = 0.6
#: A flat thing is level: its median pixel stands within this fraction of its top's height below it
LEVEL_SPREAD = 0.4
#: The workspace on the table (world x, y ranges); the robot's base and the far table lie outside.
WORKSPACE = ((-0.36, 0.32), (-0.36, 0.36))


@dataclass
class Camera:
    """A pinhole camera from an observation's 3x3 intrinsic and 3x4 world->camera extrinsic."""

    K: np.ndarray
    E: np.ndarray

    def __post_init__(self):
        self.K = np.asarray(self.K, dtype=np.float64)
        self.E = np.asarray(self.E, dtype=np.float64)
        self.R, self.t = self.E[:, :3], self.E[:, 3]
        self.origin = -self.R.T @ self.t
        self._K_inv = np.linalg.inv(self.K)
        self._rays = None
        self._roi = None  # (key, box) of roi()
        self._crop = None  # ((y0, x0), Camera) of cropped()

    def rays(self, shape) -> np.ndarray:
        """World-frame direction of each pixel, scaled so that point = origin + depth * ray."""
        if self._rays is None or self._rays.shape[:2] != tuple(shape[:2]):
            h, w = shape[:2]
            xs, ys = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
            pix = np.stack([xs, ys, np.ones_like(xs)], -1)
            cam = pix @ self._K_inv.T  # z = 1 in the camera frame
            self._rays = (cam @ self.R).astype(np.float32)  # R^T applied to each row
        return self._rays

    def points(self, depth: np.ndarray) -> np.ndarray:
        d = depth[..., 0] if depth.ndim == 3 else depth
        return self.origin.astype(np.float32) + d[..., None] * self.rays(d.shape)

    def heights(self, depth: np.ndarray) -> np.ndarray:
        """Height above the table (world z) of every pixel."""
        d = depth[..., 0] if depth.ndim == 3 else depth
        return np.float32(self.origin[2]) + d * self.rays(d.shape)[..., 2]

    def backproject(self, point, depth: np.ndarray) -> np.ndarray:
        y, x = int(point[0]), int(point[1])
        d = depth[..., 0] if depth.ndim == 3 else depth
        return self.origin + float(d[y, x]) * self.rays(d.shape)[y, x].astype(np.float64)

    def roi(self, shape, top: float = 0.1, margin: int = 4) -> tuple[int, int, int, int]:
        """``(y0, y1, x0, x1)``: the rows and columns of an image of ``shape`` through which the
        :data:`WORKSPACE` can be seen, from the table up to ``top`` metres (nothing the tools detect
        stands higher), widened by ``margin`` pixels; the whole image if none.  Depends only on the
        camera, so it is worked out once."""
        key = (tuple(shape[:2]), top, margin)
        if self._roi is None or self._roi[0] != key:
            h, w = shape[:2]
            rays = self.rays(shape).astype(np.float64)
            (xlo, xhi), (ylo, yhi) = WORKSPACE
            seen = np.zeros((h, w), bool)
            for z in (-0.01, top):
                with np.errstate(divide="ignore", invalid="ignore"):
                    s = (z - self.origin[2]) / rays[..., 2]
                p = self.origin + s[..., None] * rays
                seen |= (s > 0) & (p[..., 0] >= xlo) & (p[..., 0] <= xhi) & (p[..., 1] >= ylo) & (p[..., 1] <= yhi)
            ys, xs = np.nonzero(seen)
            box = (
                (0, h, 0, w)
                if not len(ys)
                else (
                    max(0, int(ys.min()) - margin),
                    min(h, int(ys.max()) + 1 + margin),
                    max(0, int(xs.min()) - margin),
                    min(w, int(xs.max()) + 1 + margin),
                )
            )
            self._roi = (key, box)
        return self._roi[1]

    def cropped(self, y0: int, x0: int) -> "Camera":
        """The same camera for the image cut at row ``y0`` and column ``x0`` (its principal point moved);
        the last one is kept, with its rays."""
        if self._crop is None or self._crop[0] != (y0, x0):
            K = self.K.copy()
            K[0, 2] -= x0
            K[1, 2] -= y0
            self._crop = ((y0, x0), Camera(K, self.E))
        return self._crop[1]

    def project(self, world) -> tuple[int, int] | None:
        cam = self.R @ np.asarray(world, dtype=np.float64) + self.t
        if cam[2] <= 1e-6:
            return None
        u = self.K @ cam
        return int(u[1] / u[2]), int(u[0] / u[2])

    def ray_point_on_plane(self, point, z: float = 0.0) -> np.ndarray:
        """Where the ray through pixel (y, x) meets the horizontal plane at height z."""
        ray = self.R.T @ (self._K_inv @ np.array([point[1] + 0.5, point[0] + 0.5, 1.0]))
        s = (z - self.origin[2]) / ray[2]
        return self.origin + s * ray


@dataclass
class Blob:
    """A connected component: an object proposal with its box, centroid and 3-D position."""

    kind: str
    color: str | None
    centroid: tuple[float, float]  # (y, x)
    bbox: tuple[int, int, int, int]  # y0, x0, y1, x1
    area: int
    position: np.ndarray  # world xyz of the median pixel
    anchor: np.ndarray | None = None  # appearance: mean HSV
    top: float = 0.0  # how high its pixels stand above the table (90th percentile, metres)
    extent: float = 0.0  # its horizontal size (metres, the larger side of its pixels' footprint); measured
    # for the kinds told apart by shape (cube, flash, target), 0 for the others
    middle: float = 0.0  # the median height of its pixels (metres)
    occluded: bool = False  # something taller borders it in the image: its top may be hidden (measured
    # only for a blob beside the fingers, where it matters)

    @property
    def flat(self) -> bool:
        """Lies flat rather than standing: lower than :data:`STANDING_RATIO` of its width, and of one
        height throughout (a cube beside a lying stick is as low as wide, but not level).  What the
        visible pixels say: see :func:`hidden_by_fingers` for a blob whose top may be hidden."""
        return self.top < STANDING_RATIO * self.extent and self.top - self.middle < LEVEL_SPREAD * self.top

    @property
    def pixel(self) -> tuple[int, int]:
        return int(self.centroid[0]), int(self.centroid[1])


_NOISE_KERNEL = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], np.float32)
#: Our renders estimate at most 1.9 grey levels (2.3 at +20% brightness); Gaussian noise of sigma 5
#: and 10 estimates 5.4-5.8 and 10.0-10.1.  Above this threshold the image is smoothed.
NOISE_SMOOTH_ABOVE = 3.5


def noise_sigma(rgb: np.ndarray) -> float:
    """Robust estimate of per-channel additive pixel noise (grey levels): the median absolute
    response of a Laplacian-difference kernel (which cancels smooth shading) on the red-green
    difference (which cancels the luminance texture of the scene); edges barely move a median."""
    img = np.asarray(rgb)[::2, ::2].astype(np.float32)  # i.i.d. noise survives subsampling; a quarter of the cost
    chroma = img[..., 0] - img[..., 1]  # the render's texture is mostly luminance and cancels here
    r = cv2.filter2D(chroma, -1, _NOISE_KERNEL)[1:-1, 1:-1]
    return float(np.median(np.abs(r)) / (0.6745 * 6.0 * np.sqrt(2.0)))


def denoise(rgb: np.ndarray) -> np.ndarray:
    """Smooth a noisy image before colour predicates; a clean render is returned unchanged."""
    return _smooth(rgb) if noise_sigma(rgb) > NOISE_SMOOTH_ABOVE else rgb


def _smooth(rgb: np.ndarray) -> np.ndarray:
    return cv2.GaussianBlur(np.ascontiguousarray(rgb), (5, 5), 0)


class Denoiser:
    """:func:`denoise` for the frames of one episode: the noise is estimated on the first frame and
    every ``every``-th one after it, and the last estimate's choice (smooth or not) holds in between
    (a camera's noise does not change from one frame to the next; the estimate costs as much as the
    smoothing)."""

    def __init__(self, every: int = 16):
        if every < 1:
            raise ValueError(f"every must be at least 1 (got {every})")
        self.every, self.seen, self.smooth = every, 0, False

    def __call__(self, rgb: np.ndarray) -> np.ndarray:
        if self.seen % self.every == 0:
            self.smooth = noise_sigma(rgb) > NOISE_SMOOTH_ABOVE
        self.seen += 1
        return _smooth(rgb) if self.smooth else rgb


def hsv_of(rgb: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)


def hue_mask(hsv, spec) -> np.ndarray:
    """Pixels whose hue lies within ``half`` of ``centre`` on the hue circle (OpenCV's 0-179), with
    saturation and value at least ``smin`` and ``vmin``.  ``hsv``: an HSV image, or its three planes
    (``cv2.split``: split once, many masks are cheaper)."""
    h, sat, val = cv2.split(np.ascontiguousarray(hsv)) if isinstance(hsv, np.ndarray) else hsv
    centre, half, smin, vmin = spec
    mask = cv2.LUT(h, _hue_table(int(centre), int(half)))
    mask &= cv2.compare(sat, smin, cv2.CMP_GE)
    mask &= cv2.compare(val, vmin, cv2.CMP_GE)
    return mask > 0


@lru_cache(maxsize=None)
def _hue_table(centre: int, half: int) -> np.ndarray:
    """255 for the hues within ``half`` of ``centre`` on OpenCV's 0-179 hue circle, else 0."""
    hues = np.arange(256)
    lo, hi = centre - half, centre + half
    inside = (hues >= max(lo, 0)) & (hues <= min(hi, 179))
    if lo < 0:  # the interval wraps past red
        inside |= (hues >= 180 + lo) & (hues <= 179)
    if hi > 179:
        inside |= hues <= hi - 180
    return np.where(inside, 255, 0).astype(np.uint8)


def components(mask: np.ndarray, min_area: int = 6):
    """Connected components of a boolean mask: (label image, list of (label, stats, centroid))."""
    m = np.ascontiguousarray(mask, dtype=np.uint8) if mask.dtype != bool else np.ascontiguousarray(mask).view(np.uint8)
    x, y, w, h = cv2.boundingRect(m)  # labelled within the set pixels' box: most masks are sparse
    labels = np.zeros(m.shape, np.int32)
    if w == 0 or h == 0:
        return labels, []
    n, box_labels, stats, cents = cv2.connectedComponentsWithStats(m[y : y + h, x : x + w], connectivity=8)
    labels[y : y + h, x : x + w] = box_labels
    stats[:, 0] += x
    stats[:, 1] += y
    cents += (x, y)
    out = [(i, stats[i], cents[i]) for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= min_area]
    return labels, out


def split_components(mask: np.ndarray, min_area: int = 6, kernel: int = 7, min_core: int = 6):
    """Like :func:`components`, but a component holding two or more cores (what survives an
    erosion) is cut into the parts nearest to each core: two discs that touch in the image, side by
    side on the table, come apart at their neck."""
    m = np.ascontiguousarray(mask).astype(np.uint8)
    x, y, w, h = cv2.boundingRect(m)
    if w == 0 or h == 0:
        return np.zeros(m.shape, np.int32), []
    # the same split within the set pixels' box, widened so that the erosion sees the zeros around it
    pad = kernel // 2 + 1
    ya, xa, yb, xb = max(0, y - pad), max(0, x - pad), min(m.shape[0], y + h + pad), min(m.shape[1], x + w + pad)
    box_labels, parts = _split_components(m[ya:yb, xa:xb], min_area, kernel, min_core)
    labels = np.zeros(m.shape, np.int32)
    labels[ya:yb, xa:xb] = box_labels
    for _, stats, centroid in parts:
        stats[0] += xa
        stats[1] += ya
        centroid += (xa, ya)
    return labels, parts


def _split_components(mask: np.ndarray, min_area: int, kernel: int, min_core: int):
    labels, comps = components(mask, min_area)
    core = cv2.erode(mask.astype(np.uint8), np.ones((kernel, kernel), np.uint8))
    n_core, core_labels, core_stats, _ = cv2.connectedComponentsWithStats(core, connectivity=8)
    out, next_label, parts = np.zeros_like(labels), 1, []
    for i, st, c in comps:
        x0, y0, w, h = (int(v) for v in st[:4])
        box = (slice(y0, y0 + h), slice(x0, x0 + w))  # a component's cores lie within its box
        own = labels[box] == i
        box_cores = core_labels[box]
        cores = [k for k in np.unique(box_cores[own]) if k and core_stats[k, cv2.CC_STAT_AREA] >= min_core]
        if len(cores) < 2:
            out[box][own] = next_label
            new_labels = [next_label]
        else:
            dist = np.stack([cv2.distanceTransform((box_cores != k).astype(np.uint8), cv2.DIST_L2, 3) for k in cores])
            nearest_core = np.argmin(dist, axis=0)
            for j in range(len(cores)):
                out[box][own & (nearest_core == j)] = next_label + j
            new_labels = list(range(next_label, next_label + len(cores)))
        next_label = new_labels[-1] + 1
        for lab in new_labels:
            ys, xs = np.nonzero(out[box] == lab)
            if len(ys) < min_area:
                continue
            ys, xs = ys + y0, xs + x0
            by0, bx0 = int(ys.min()), int(xs.min())
            stats = np.array([bx0, by0, int(xs.max()) - bx0 + 1, int(ys.max()) - by0 + 1, len(ys)])
            parts.append((lab, stats, np.array([xs.mean(), ys.mean()], dtype=np.float64)))
    return out, parts


def _blobs(
    kind,
    color,
    mask,
    camera,
    depth,
    hsv,
    min_area,
    max_area=100000,
    split=False,
    height=None,
    shape=True,
    compact=False,
    hand=None,
    memo: "_Memo | None" = None,
    slot: str = "",
):
    """One :class:`Blob` per connected component of ``mask``.  With the ``height`` map and the hand's
    world ``xyz``, a blob beside the fingers also says whether something taller borders it
    (:attr:`Blob.occluded`).  ``shape=False`` leaves out the footprint's width (``extent`` stays 0), for
    the kinds that are not told apart by shape; ``compact`` keeps only components whose box is at most
    three times as long as wide.  With ``memo``, a component whose pixels and surroundings did not change
    since the previous frame keeps that frame's measurements (``slot`` names this call's mask)."""
    labels, comps = (split_components if split else components)(mask, min_area)
    blobs = []
    d = depth[..., 0] if depth.ndim == 3 else depth
    rays = camera.rays(d.shape)
    (xlo, xhi), (ylo, yhi) = WORKSPACE
    for i, st, c in comps:
        x0, y0, w, h, area = (int(v) for v in st)
        if area > max_area or compact and max(w, h) > 3 * min(w, h):
            continue
        sel = labels[y0 : y0 + h, x0 : x0 + w] == i
        key = (x0, y0, w, h, area)
        known = memo.recall(slot, key, sel) if memo is not None else None
        if known is not None:
            blob = known[0]
        else:
            blob = _measure(
                kind, color, sel, (y0, x0, h, w, area), c, camera.origin, d, rays, hsv, shape, (xlo, xhi, ylo, yhi)
            )
            if memo is not None:
                memo.keep(slot, key, sel, blob)
        if blob is None:
            continue
        # the caller's own copy (detect() moves it into the image's frame); the centroid as labelled now,
        # which rounds in its last digit with where the mask's other pixels lie
        blob = replace(blob, centroid=(float(c[1]), float(c[0])))
        if shape and height is not None and hand is not None and _beside_fingers(blob, hand):
            blob = replace(blob, occluded=_overtopped(labels, i, (y0, x0, h, w), height, blob.top))
        blobs.append(blob)
    return blobs


def _measure(kind, color, sel, box, centroid, origin, d, rays, hsv, shape, workspace) -> "Blob | None":
    """The :class:`Blob` of one component (``sel``: its pixels within its ``box``), or None when it lies
    outside the workspace."""
    y0, x0, h, w, area = box
    xlo, xhi, ylo, yhi = workspace
    pts = origin + d[y0 : y0 + h, x0 : x0 + w][sel][:, None] * rays[y0 : y0 + h, x0 : x0 + w][sel]
    pos, top = _percentiles(pts, (50, 90))
    if not (xlo <= pos[0] <= xhi and ylo <= pos[1] <= yhi):
        return None
    anchor = np.array(cv2.mean(hsv[y0 : y0 + h, x0 : x0 + w], mask=sel.view(np.uint8))[:3])
    extent = 0.0
    if shape:
        # the footprint measured along its own minimum-area rectangle: a cube turned 45 degrees is as
        # wide as a square one, not as wide as its diagonal
        angle = np.deg2rad(cv2.minAreaRect((pts[:, :2] * 1000).astype(np.float32))[2])
        axes = np.array([[np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]])
        low, high = _percentiles((pts[:, :2] - pos[:2]) @ axes.T, (5, 95))
        extent = float(np.max(high - low))
    return Blob(
        kind,
        color,
        (float(centroid[1]), float(centroid[0])),
        (y0, x0, y0 + h, x0 + w),
        area,
        pos.astype(np.float64),
        anchor,
        float(top[2]),
        extent,
        float(pos[2]),
        False,
    )


class _Memo:
    """What :class:`Detector` carries from one frame to the next: each mask's measured components,
    and the previous frame's image, depth and height map to tell whether anything under them changed."""

    PAD = 2  # a component's measurements read its pixels and, for occlusion, a ring this wide around it

    def __init__(self, old: dict, last: tuple | None, now: tuple, camera: tuple):
        self.old, self.new, self.last, self.now, self.camera = old, {}, last, now, camera
        self.reused = self.measured = 0

    def recall(self, slot: str, key: tuple, sel: np.ndarray):
        """``(blob,)`` measured on the previous frame for this component, if nothing under it changed."""
        if self.last is None:
            return None
        entry = self.old.get(slot, {}).get(key)
        if entry is None or not np.array_equal(entry[0], sel):
            return None
        x0, y0, w, h, _ = key
        box = (slice(max(0, y0 - self.PAD), y0 + h + self.PAD), slice(max(0, x0 - self.PAD), x0 + w + self.PAD))
        if not all(np.array_equal(before[box], after[box]) for before, after in zip(self.last, self.now)):
            return None
        self.new.setdefault(slot, {})[key] = entry
        self.reused += 1
        return (entry[1],)

    def keep(self, slot: str, key: tuple, sel: np.ndarray, blob) -> None:
        self.new.setdefault(slot, {})[key] = (sel, blob)
        self.measured += 1


class Detector:
    """:func:`detect` over the frames of one episode, measuring again only what changed.

    Most of a frame's objects stand still while the arm moves: a component whose pixels are the
    same as on the previous call, with nothing changed in the image, the depth or the gripper's
    exclusion under it or just around it, keeps the measurements it had (its position, top, width
    and colour are functions of those pixels alone).  The blobs are those :func:`detect` returns on
    the same frame, field for field.  One instance per episode; ``reset`` forgets.
    """

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self._last = None  # (camera matrices, (rgb, depth, height)) of the previous call, cropped
        self._blobs: dict = {}
        self.reused = self.measured = 0

    def __call__(
        self,
        rgb,
        depth,
        camera: "Camera",
        kinds=("cube", "container", "target", "flash"),
        min_area: int = 8,
        exclude=None,
    ) -> list["Blob"]:
        return detect(rgb, depth, camera, kinds, min_area, exclude, _detector=self)

    def _begin(self, camera: "Camera", rgb, depth, height) -> _Memo:
        now = (np.array(rgb), np.array(depth), np.array(height))  # copies: a caller may reuse its buffers
        last = None
        if (
            self._last is not None
            and self._last[1][0].shape == rgb.shape
            and self._last[1][1].shape == depth.shape
            and np.array_equal(self._last[0][0], camera.K)
            and np.array_equal(self._last[0][1], camera.E)
        ):
            last = self._last[1]
        return _Memo(self._blobs, last, now, (camera.K, camera.E))

    def _end(self, memo: _Memo) -> None:
        # the frame and its measurements are kept together: a call that raised midway leaves both as they were
        self._last = (memo.camera, memo.now)
        self._blobs = memo.new
        self.reused += memo.reused
        self.measured += memo.measured


def _beside_fingers(blob: "Blob", hand) -> bool:
    """Whether the fingers stand close enough beside ``blob``, at its level, to hide its top (where
    :attr:`Blob.occluded` matters: :func:`hidden_by_fingers`)."""
    return (
        hand[2] < blob.top + FINGERS_ABOVE
        and float(np.linalg.norm(blob.position[:2] - np.asarray(hand)[:2])) < FINGERS_NEAR
    )


def _percentiles(values: np.ndarray, qs) -> list[np.ndarray]:
    """The ``q``-th percentile of each column of ``values`` for each ``q`` of ``qs`` (numpy's linear
    rule), from one partial sort: a blob of thousands of pixels needs no full sort."""
    n = len(values)
    at = [q / 100.0 * (n - 1) for q in qs]
    kth = sorted({k for a in at for k in (int(a), min(int(a) + 1, n - 1))})
    part = np.partition(values, kth, axis=0)
    return [part[int(a)] + (part[min(int(a) + 1, n - 1)] - part[int(a)]) * (a - int(a)) for a in at]


#: a blob is occluded when this share of the pixels just around it stand over its top (fingers closing
#: on a cube hide its upper half, and what is left of it looks flat)
OCCLUDED_SHARE = 0.1


def _overtopped(labels, i, box, height, top, pad=2) -> bool:
    y0, x0, h, w = box
    ya, xa = max(0, y0 - pad), max(0, x0 - pad)
    yb, xb = min(height.shape[0], y0 + h + pad), min(height.shape[1], x0 + w + pad)
    own = (labels[ya:yb, xa:xb] == i).astype(np.uint8)
    ring = (cv2.dilate(own, np.ones((3, 3), np.uint8), iterations=pad) > 0) & (own == 0)
    return bool(ring.any() and np.mean(height[ya:yb, xa:xb][ring] > top + 0.01) > OCCLUDED_SHARE)


DEPTH_EDGE = 0.015  # metres between neighbouring pixels: a cube's own faces never jump this much


def depth_edges(depth: np.ndarray, jump: float = DEPTH_EDGE) -> np.ndarray:
    """Pixels whose depth differs from a 4-neighbour's by more than ``jump`` (object boundaries)."""
    d = depth[..., 0] if depth.ndim == 3 else depth
    edge = np.zeros(d.shape, bool)
    dy = np.abs(np.diff(d, axis=0)) > jump
    dx = np.abs(np.diff(d, axis=1)) > jump
    edge[1:] |= dy
    edge[:-1] |= dy
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    return edge


def detect(
    rgb: np.ndarray,
    depth: np.ndarray,
    camera: Camera,
    kinds=("cube", "container", "target", "flash"),
    min_area: int = 8,
    exclude: np.ndarray | None = None,
    _detector: "Detector | None" = None,
) -> list[Blob]:
    """Object proposals of the current front view.

    * ``cube``: saturated red/green/blue pixels standing off the table;
    * ``flash``: saturated red pixels lying flat (a flashing target's rings), away from red cubes;
    * ``container``: unsaturated pixels 4-9 cm above the table;
    * ``target``: flat discs on the table, grey or purple (with their white rings);
    * ``button``: unsaturated caps 1.2-4 cm high, apart from any container;
    * ``block``: anything 1.2-5 cm high, of any colour (a button, a cube of an unknown colour);
    * ``peg``: the ends of pegs lying on the table, strongly saturated and clear of the table's hue,
      one blob per end: pixels are split by hue around the commonest one, so that the two
      differently coloured links of a peg come apart (``anchor`` holds the end's mean HSV).

    ``exclude`` is a world xyz (the gripper, from proprioception): no grey object within 6 cm of it
    horizontally and above 2 cm is proposed, so that the robot's own fingers are not taken for objects
    (saturated cubes are proposed wherever they are, in the gripper too).  Over an episode's frames,
    :class:`Detector` gives the same blobs for less.
    """
    y0, y1, x0, x1 = camera.roi(rgb.shape)
    if (y0, y1, x0, x1) == (0, rgb.shape[0], 0, rgb.shape[1]):
        return _detect(rgb, depth, camera, kinds, min_area, exclude, _detector)
    # only the rows and columns that can show the workspace are looked at; pixels back in the image's frame
    blobs = _detect(rgb[y0:y1, x0:x1], depth[y0:y1, x0:x1], camera.cropped(y0, x0), kinds, min_area, exclude, _detector)
    for b in blobs:
        b.centroid = (b.centroid[0] + y0, b.centroid[1] + x0)
        b.bbox = (b.bbox[0] + y0, b.bbox[1] + x0, b.bbox[2] + y0, b.bbox[3] + x0)
    return blobs


def _detect(rgb, depth, camera, kinds, min_area, exclude, detector=None) -> list[Blob]:
    hsv = hsv_of(rgb)
    planes = cv2.split(hsv)  # the colour masks below threshold the planes: split once
    height = raw_height = camera.heights(depth)
    if exclude is not None and exclude[2] < 0.2:
        gripper = camera.project(exclude)
        if gripper is not None:
            r = int(max(10, 0.07 * camera.K[0, 0] / max(0.15, np.linalg.norm(exclude - camera.origin))))
            # raised within a disc of radius r around the gripper's pixel (worked out within its box)
            ya, yb = max(0, gripper[0] - r), min(height.shape[0], gripper[0] + r + 1)
            xa, xb = max(0, gripper[1] - r), min(height.shape[1], gripper[1] + r + 1)
            if ya < yb and xa < xb:
                ys, xs = np.ogrid[ya:yb, xa:xb]
                near = (ys - gripper[0]) ** 2 + (xs - gripper[1]) ** 2 < r * r
                height = height.copy()
                box = height[ya:yb, xa:xb]
                box[near & (box > 0.02)] = 1.0
    memo = detector._begin(camera, rgb, depth, height) if detector is not None else None
    measure = dict(hand=exclude, memo=memo)
    out: list[Blob] = []
    cubes: list[Blob] = []
    discs: list[Blob] = []
    if "cube" in kinds or "flash" in kinds:
        edges = depth_edges(depth)
        # red discs lying flat: a lit target's red and white rings closed into one disc (and the halves
        # of a disc that the fingers split back into one), apart again where depth jumps (a cube held
        # over a lit target); saturated red is never the robot's grey, so no gripper exclusion.  Only
        # red and unsaturated pixels are closed over: the table between two red cubes side by side
        # does not join them into one wide, flat-looking thing
        red = hue_mask(planes, FLASH_RED) & (raw_height < CUBE_HEIGHT[1])
        m = cv2.morphologyEx(red.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((7, 7), np.uint8)) > 0
        m &= red | (planes[1] <= GREY_MAX_SAT)
        discs = [
            b
            for b in _blobs(
                "flash",
                "red",
                m & ~edges,
                camera,
                depth,
                hsv,
                FLASH_MIN_AREA,
                height=raw_height,
                slot="flash",
                **measure,
            )
            if b.flat and not hidden_by_fingers(b, exclude)
        ]
        cube_band = (raw_height > CUBE_HEIGHT[0]) & (raw_height < CUBE_HEIGHT[1]) & ~edges
        for color, spec in CUBE_COLORS.items():
            # saturated colours are never the robot's grey fingers: no exclusion (a held cube is seen)
            m = hue_mask(planes, spec) & cube_band
            # a piece of a red disc is no cube, however tall the renderer makes the disc
            cubes += [
                b
                for b in _blobs(
                    "cube", color, m, camera, depth, hsv, min_area, height=raw_height, slot=f"cube:{color}", **measure
                )
                if hidden_by_fingers(b, exclude) or not b.flat and not (color == "red" and _part_of_disc(b, discs))
            ]
    if "cube" in kinds:
        out += cubes
    if "flash" in kinds:
        out += [
            b
            for b in discs
            if not any(c.color == "red" and np.linalg.norm(c.position[:2] - b.position[:2]) < 0.03 for c in cubes)
        ]
    grey = planes[1] <= GREY_MAX_SAT
    cont_mask = None
    if "container" in kinds or "button" in kinds:
        m = grey & (height > CONTAINER_HEIGHT[0]) & (height < CONTAINER_HEIGHT[1])
        cont_mask = cv2.morphologyEx(m.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    if "container" in kinds:
        # compact, not an arm's edge
        out += _blobs(
            "container",
            None,
            cont_mask > 0,
            camera,
            depth,
            hsv,
            18 * min_area,
            shape=False,
            compact=True,
            slot="container",
            **measure,
        )
    if "button" in kinds:
        near_cont = cv2.dilate(cont_mask, np.ones((9, 9), np.uint8)) > 0
        m = grey & (height > 0.012) & (height < 0.04) & ~near_cont
        m = cv2.morphologyEx(m.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
        out += _blobs("button", None, m, camera, depth, hsv, 2 * min_area, shape=False, slot="button", **measure)
    targets: list[Blob] = []
    if "target" in kinds or "block" in kinds:
        low = (height < CUBE_HEIGHT[1]) & (height > -0.01)
        m = grey & (height <= FLAT_MAX) & (height > -0.01)
        purple = hue_mask(planes, TARGET_PURPLE) & low
        if purple.any():  # purple and white rings into one disc, however tall the renderer makes it
            ring = cv2.morphologyEx(purple.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8)) > 0
            disc = cv2.morphologyEx(ring.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8)) > 0
            m |= disc & (grey | ring)
        m = cv2.morphologyEx(m.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
        targets = [
            b
            for b in _blobs("target", None, m, camera, depth, hsv, 2 * min_area, split=True, slot="target", **measure)
            if (b.flat or b.top <= FLAT_MAX) and not _solid_purple(b, grey, purple)
        ]
        target_mask = m
    if "target" in kinds:
        out += targets
    if "block" in kinds:
        m = (height > BLOCK_HEIGHT[0]) & (height < BLOCK_HEIGHT[1])
        if targets:  # a lit or raised target disc is no block, and a block on it stays a block of its own
            m &= ~(cv2.dilate(target_mask.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0) | (
                height > max(b.top for b in targets) + 0.004
            )
        m = cv2.morphologyEx(m.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0
        out += _blobs("block", None, m, camera, depth, hsv, 2 * min_area, shape=False, slot="block", **measure)
    if "peg" in kinds:
        out += _peg_ends(hsv, raw_height, camera, depth, min_area, measure)
    if detector is not None:
        detector._end(memo)
    return out


def _solid_purple(blob: Blob, grey: np.ndarray, purple: np.ndarray) -> bool:
    """Purple throughout, with none of a target's pale rings: a purple object (a cube), not a target.
    A target's box is 14-32% pale and 29-52% purple in both renderers; a purple cube's, 0% and 84%."""
    y0, x0, y1, x1 = blob.bbox
    box = (slice(y0, y1), slice(x0, x1))
    return bool(grey[box].mean() < SOLID_MAX_PALE and purple[box].mean() > SOLID_MIN_PURPLE)


#: the fingers hide an object's top when they are this close to it (horizontally, metres) and at most
#: FINGERS_ABOVE over its visible top (closing on a cube, not passing high over a lit target)
FINGERS_NEAR = 0.05
FINGERS_ABOVE = 0.03


def hidden_by_fingers(blob: Blob, hand) -> bool:
    """Whether the fingers (the hand's world ``xyz``, from proprioception) stand beside ``blob`` at
    its own level, and something taller borders it in the image: then what is left of a cube may look
    flat, so its shape says nothing."""
    return (
        blob.occluded
        and hand is not None
        and hand[2] < blob.top + FINGERS_ABOVE
        and float(np.linalg.norm(blob.position[:2] - np.asarray(hand)[:2])) < FINGERS_NEAR
    )


def _part_of_disc(blob: Blob, discs: list[Blob]) -> bool:
    """Whether ``blob`` lies within one of the flat ``discs`` and stands no higher than it."""
    return any(
        np.linalg.norm(blob.position[:2] - d.position[:2]) < max(0.01, d.extent / 2) and blob.top < d.top + 0.005
        for d in discs
    )


def hue_distance(a: float, b: float) -> float:
    """Distance on OpenCV's hue circle (0-179)."""
    d = abs(float(a) - float(b)) % 180.0
    return min(d, 180.0 - d)


def _peg_ends(hsv, height, camera, depth, min_area, measure) -> list[Blob]:
    h, s = hsv[..., 0], hsv[..., 1]
    band = (s >= PEG_MIN_SAT) & (height > PEG_HEIGHT[0]) & (height < PEG_HEIGHT[1])
    cool = (h >= PEG_HUES[0]) & (h <= PEG_HUES[1])
    m = band & cool
    warm = band & ~cool
    if warm.any():
        # an orange or red end shares the hues of the table and of the box: kept where it stands as
        # high as a lying link and nothing taller than one stands beside it (the box's sides do)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(warm.astype(np.uint8))
        taller = cv2.dilate((height > PEG_TOP).astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
        beside_taller = set(np.unique(labels[warm & taller]).tolist())
        for i in range(1, n):
            if i in beside_taller:
                continue
            x0, y0, w, hgt = (int(v) for v in stats[i, :4])
            box = (slice(y0, y0 + hgt), slice(x0, x0 + w))
            part = labels[box] == i
            if float(np.median(height[box][part])) >= PEG_WARM_MIN_TOP:
                m[box] |= part
    if not m.any():
        return []
    commonest = int(np.argmax(np.bincount(h[m].astype(np.int64), minlength=180)))
    dist = np.abs(h.astype(np.int16) - commonest) % 180
    same = np.minimum(dist, 180 - dist) <= PEG_HUE_SPLIT
    out = []
    for n, part in enumerate((m & same, m & ~same)):
        out += _blobs("peg", None, part, camera, depth, hsv, min_area, slot=f"peg:{n}", **measure)
    return out


def nearest(blobs, position, kind: str | None = None, max_dist: float = 0.05):
    """The blob of ``kind`` nearest (horizontally) to a world position, within ``max_dist``."""
    best, best_d = None, max_dist
    for b in blobs:
        if kind is not None and b.kind != kind:
            continue
        d = float(np.linalg.norm(b.position[:2] - np.asarray(position)[:2]))
        if d < best_d:
            best, best_d = b, d
    return best


class FlowTracker:
    """Pyramidal Lucas-Kanade optical flow (OpenCV) that carries image points from frame to frame."""

    def __init__(self, win: int = 21, levels: int = 3):
        self.params = dict(
            winSize=(win, win), maxLevel=levels, criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 20, 0.03)
        )
        self.prev = None

    def reset(self) -> None:
        self.prev = None

    def step(self, rgb: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Move ``points`` ((N, 2) as (y, x)) from the previous frame into this one.

        Returns the new points and a per-point validity flag; the first call only stores the frame.
        """
        grey = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 2)
        if self.prev is None or not len(pts):
            self.prev = grey
            return pts, np.ones(len(pts), bool)
        p0 = pts[:, ::-1].reshape(-1, 1, 2).copy()
        p1, status, _ = cv2.calcOpticalFlowPyrLK(self.prev, grey, p0, None, **self.params)
        self.prev = grey
        ok = status.reshape(-1).astype(bool)
        moved = p1.reshape(-1, 2)[:, ::-1]
        return np.where(ok[:, None], moved, pts), ok
