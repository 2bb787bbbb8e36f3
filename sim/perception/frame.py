"""What perception works on and gives: RGB-D frames, object templates, detections, the oven's percept.

Plain data (numpy only); the rest of :mod:`sim.perception` computes them from pictures.
"""


from dataclasses import dataclass, field

import numpy as np


@dataclass
class Frame:
    """One RGB-D picture: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) metres (0 = no return),
    ``intrinsic`` (3, 3), ``extrinsic`` (3, 4) world -> camera in OpenCV's convention."""

    rgb: np.ndarray
    depth: np.ndarray
    intrinsic: np.ndarray
    extrinsic: np.ndarray
    time: float = 0.0

    def points(self) -> np.ndarray:
        """World coordinates of every pixel, (H, W, 3); NaN where there is no depth."""
        h, w = self.depth.shape
        fx, fy, cx, cy = self.intrinsic[0, 0], self.intrinsic[1, 1], self.intrinsic[0, 2], self.intrinsic[1, 2]
        u, v = _pixel_grid(h, w)
        z = self.depth.astype(np.float32)
        cam = np.stack(((u - cx) * z / fx, (v - cy) * z / fy, z), axis=-1)
        R, t = self.extrinsic[:, :3], self.extrinsic[:, 3]
        world = (cam - t) @ R  # R^T (p - t) for row vectors
        world[z <= 0] = np.nan
        return world

    def camera_position(self) -> np.ndarray:
        """Where the camera is in the world, x, y, z (by the extrinsic the picture carries)."""
        R, t = self.extrinsic[:, :3], self.extrinsic[:, 3]
        return -R.T @ t

    def project(self, point) -> tuple[float, float, float]:
        """Pixel (u, v) and depth of a world point."""
        p = self.extrinsic[:, :3] @ np.asarray(point, float) + self.extrinsic[:, 3]
        uvw = self.intrinsic @ p
        return uvw[0] / uvw[2], uvw[1] / uvw[2], p[2]


@dataclass(frozen=True)
class Template:
    """What an object category looks like: hue (OpenCV's 0..180), least saturation, size (m)."""

    hue: float
    min_saturation: float
    height: float
    length: float  # longer horizontal extent
    width: float  # shorter horizontal extent
    #: an upright cylinder (the cup, the bottle): the camera sees its near half, so its centre
    #: is corrected away from the camera, not taken from its top face; a model made from another
    #: (:func:`sim.perception.colour.in_colour`: the spare cup, the cup's shape in red) keeps it
    round: bool = False

    @staticmethod
    def of(category: str | None, templates: dict[str, "Template"] | None = None) -> "Template | None":
        """The model of a category among ``templates`` (default :data:`TEMPLATES`); None if none."""
        return None if category is None else (templates or TEMPLATES).get(category)


#: the known objects of the kitchen (the robot's "pre-trained" models)
TEMPLATES: dict[str, Template] = {
    "cup": Template(hue=113, min_saturation=120, height=0.09, length=0.07, width=0.07, round=True),
    "bottle": Template(hue=60, min_saturation=120, height=0.20, length=0.064, width=0.064, round=True),
    "pen": Template(hue=162, min_saturation=120, height=0.012, length=0.142, width=0.012),
    "box": Template(hue=88, min_saturation=120, height=0.05, length=0.09, width=0.06),
}


#: the default objects that are upright cylinders (by their models: ``Template.round``; with
#: other models, such as the spare cup's, ask the model: ``Template.of(category, templates).round``)
ROUND = tuple(name for name, t in TEMPLATES.items() if t.round)


@dataclass
class Plane:
    height: float
    mask: np.ndarray  # (H, W) bool, pixels on the plane
    region: np.ndarray  # (H, W) bool, the plane's pixels
    pixels: int
    hull_xy: np.ndarray | None = None  # (V, 2) its outline on the floor plan (convex, world x, y)


@dataclass
class Detection:
    category: str | None  # None: matches no template
    position: np.ndarray  # world (x, y, z) of the cluster's centre
    height: float
    length: float
    width: float
    hue: float
    saturation: float
    pixels: int
    distance: float  # to the best template (lower is better)
    bottom: float = 0.0  # lowest z of the cluster
    centred: bool = False  # position from the top face (no near-side correction needed)
    place: str = ""  # the place it stands on ("" inside the oven, or not on a place)
    colour: str = ""  # its colour's name from its pixels (sim.perception.colour: "blue", "red", ...)
    #: its long axis on the floor plan (unit world x, y, z=0; either sign) when it is elongated
    #: (a pen lying down: a top grasp closes the fingers across it), else None
    axis: np.ndarray | None = None


@dataclass
class OvenPercept:
    position: np.ndarray  # world (x, y) of the body's centre
    yaw: float  # of the oven's front (local +x) in the world
    top: float  # z of its top
    door_angle: float | None  # radians, None when the door is not seen
    display: str | None  # "idle" | "heating" | "done", None when the display is not seen
    contents: list[Detection] = field(default_factory=list)  # objects seen inside
    inside_seen: float = 0.0  # the share of the cavity's floor in view (0: none, the door shut)


_GRIDS: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def _pixel_grid(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    grid = _GRIDS.get((h, w))
    if grid is None:
        grid = _GRIDS[(h, w)] = tuple(np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32)))
    return grid


@dataclass(frozen=True)
class PlaceRegion:
    """A place of the map where objects stand: an axis-aligned rectangle and its height."""

    name: str
    x: tuple[float, float]
    y: tuple[float, float]
    height: float

    def holds(self, p, tol: float = 0.05) -> bool:
        return (self.x[0] - tol <= p[0] <= self.x[1] + tol and self.y[0] - tol <= p[1] <= self.y[1] + tol
                and abs(p[2] - self.height) < 0.04)


@dataclass
class Percept:
    """What one look gave: objects with their place, the oven, the fluents."""

    detections: list[Detection]
    oven: OvenPercept | None
    fluents: set[str]
    seen_places: set[str]
