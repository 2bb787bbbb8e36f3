"""Perception from the head RGB-D camera, in the paper's way (Section 4.3.3).

The largest horizontal plane, clusters of points above it, HSV colour and size features of each
cluster matched against known object templates -> categories and positions; the oven's pose and
door angle from its points, its display state from the display's colour. :func:`fluents` turns
that into kitchen.lp's observable fluents.

Inputs are images, camera parameters and the robot's joint readings only (no simulator ground
truth). The module needs numpy and OpenCV only, no simulator: it could move to
``kejia_bt/perception`` as it is (the oven model it needs is passed in, duck-typed as
:class:`sim.env.oven.OvenGeometry`).

Parts: :mod:`~sim.perception.frame` (the data), :mod:`~sim.perception.surfaces` (planes and the
objects on them), :mod:`~sim.perception.oven` (the oven), :mod:`~sim.perception.evaluation`
(against the simulator's ground truth; tests and benchmarks only). :func:`perceive` puts them
together.
"""

from __future__ import annotations

import math

import numpy as np

from sim.perception.frame import (
    ROUND,
    TEMPLATES,
    Detection,
    Frame,
    OvenPercept,
    Percept,
    PlaceRegion,
    Plane,
    Template,
)
from sim.perception.oven import camera_floor_xy, cavity_contents, find_oven, in_footprint
from sim.perception.surfaces import clusters_above, horizontal_planes, surface_normals


def perceive(frame: Frame, places: list[PlaceRegion], oven_geom=None, oven_name: str = "oven",
             min_pixels: int = 15, templates: dict[str, Template] | None = None) -> Percept:
    """Objects on the places in view (``on(O,P)``), the oven's door (``door_open`` /
    ``door_close``), its display (``heating``; ``done`` means ``cooked(corn)`` when the cup is
    inside), objects seen inside the oven through its open door (``in(O,oven)``)."""
    pts = frame.points()
    normals = surface_normals(pts)
    planes = horizontal_planes(frame, pts, normals=normals)
    fluents: set[str] = set()
    detections: list[Detection] = []
    seen: set[str] = set()
    oven = find_oven(frame, oven_geom, pts, planes=planes, normals=normals) if oven_geom is not None else None
    cam = camera_floor_xy(frame)
    for plane in planes:
        on_place = [pl for pl in places if abs(pl.height - plane.height) < 0.03]
        if not on_place:
            continue
        skip = None if oven is None else (lambda xy: in_footprint(xy, oven, oven_geom))
        for det in clusters_above(frame, plane, pts, min_pixels=min_pixels, normals=normals, skip=skip,
                                  templates=templates):
            model = Template.of(det.category, templates)
            if model is not None and model.round and not det.centred:
                # the camera sees a round object's near half: the visible points' centre lies
                # 2r/pi nearer the camera than the axis
                away = det.position[:2] - cam
                away /= max(1e-9, np.linalg.norm(away))
                det.position[:2] += away * (2 / math.pi) * (model.length / 2)
            if oven is not None and in_footprint(det.position[:2], oven, oven_geom):
                continue  # the oven's own parts, or what is inside it (see below)
            base = det.position.copy()
            base[2] = plane.height
            place = next((pl for pl in on_place if pl.holds(base)), None)
            if place is None:
                continue
            seen.add(place.name)
            det.place = place.name
            detections.append(det)
            if det.category is not None:
                fluents.add(f"on({det.category},{place.name})")
        seen.update(pl.name for pl in on_place)
    if oven is not None:
        if oven.door_angle is not None:
            open_ = oven.door_angle >= oven_geom.s.closed_angle
            fluents.add(f"door_open({oven_name})" if open_ else f"door_close({oven_name})")
        if oven.display == "heating":
            fluents.add(f"heating({oven_name})")
        if oven.door_angle is None or oven.door_angle > 0.1:  # (a shut door hides the cavity)
            oven.contents, oven.inside_seen = cavity_contents(frame, pts, oven, oven_geom, normals=normals,
                                                              templates=templates)
        for det in oven.contents:
            if det.category is not None:
                fluents.add(f"in({det.category},{oven_name})")
    return Percept(detections=detections, oven=oven, fluents=fluents, seen_places=seen)


__all__ = ["ROUND", "TEMPLATES", "Detection", "Frame", "OvenPercept", "Percept", "PlaceRegion", "Plane", "Template",
           "clusters_above", "find_oven", "horizontal_planes", "perceive"]
