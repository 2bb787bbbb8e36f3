"""The kitchen's movable things: the cup of corn, the bottle, the pen, the box, and the person.

Builders take the scene and a material factory (``mat(key, **kw)``: the kitchen's randomisable
colours); sizes are module constants that perception's templates and the people's acts match.
"""

from __future__ import annotations

import numpy as np
import sapien

from sim.env.oven import material

CORN = (0.98, 0.78, 0.10)
POPCORN = (0.99, 0.97, 0.88)

# object dimensions
CUP_RADIUS, CUP_HEIGHT = 0.035, 0.09
BOTTLE_RADIUS, BOTTLE_HEIGHT = 0.032, 0.20
PEN_RADIUS, PEN_HALF_LENGTH = 0.006, 0.065
BOX_HALF = (0.045, 0.03, 0.025)
OBJECTS = ("cup", "bottle", "pen", "box")
# the person (an unmapped obstacle for navigation): a kinematic upright cylinder, 0.4 m wide, 1.7 m tall
PERSON_RADIUS, PERSON_HEIGHT = 0.2, 1.7
PERSON_PARK = (30.0, 30.0)  # where the person waits out of the flat (beyond the laser's 8 m from anywhere inside)

_Q_X_TO_Z = [np.sqrt(0.5), 0.0, -np.sqrt(0.5), 0.0]  # rotation about y by -90 deg: x -> z (upright cylinders)


def yaw_quat(yaw: float) -> list[float]:
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]


def static_boxes(scene, name, boxes, mat, initial_pose=None):
    """A static actor from boxes given as (lo, hi) corners."""
    b = scene.create_actor_builder()
    for lo, hi in boxes:
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        pose = sapien.Pose(p=((lo + hi) / 2).tolist())
        half = ((hi - lo) / 2).tolist()
        b.add_box_collision(pose=pose, half_size=half)
        b.add_box_visual(pose=pose, half_size=half, material=mat)
    b.initial_pose = initial_pose or sapien.Pose()
    return b.build_static(name=name)


def build_cup(scene, mat):
    """The cup (an upright cylinder) with its corn on top; returns (actor, the corn's material)."""
    b = scene.create_actor_builder()
    up = sapien.Pose(q=_Q_X_TO_Z)
    b.add_cylinder_collision(pose=up, radius=CUP_RADIUS, half_length=CUP_HEIGHT / 2, density=400)
    b.add_cylinder_visual(pose=up, radius=CUP_RADIUS, half_length=CUP_HEIGHT / 2,
                          material=mat("cup", roughness=0.3))
    content = material(CORN, roughness=0.9)
    b.add_cylinder_visual(pose=sapien.Pose(p=[0, 0, CUP_HEIGHT / 2], q=_Q_X_TO_Z), radius=CUP_RADIUS - 0.005,
                          half_length=0.0015, material=content, name="content")
    b.initial_pose = sapien.Pose(p=[0, 1.2, 1.0])
    return b.build(name="cup"), content

def build_bottle(scene, mat):
    b = scene.create_actor_builder()
    body = sapien.Pose(p=[0, 0, -0.025], q=_Q_X_TO_Z)
    neck = sapien.Pose(p=[0, 0, BOTTLE_HEIGHT / 2 - 0.025], q=_Q_X_TO_Z)
    b.add_cylinder_collision(pose=body, radius=BOTTLE_RADIUS, half_length=BOTTLE_HEIGHT / 2 - 0.025, density=300)
    b.add_cylinder_visual(pose=body, radius=BOTTLE_RADIUS, half_length=BOTTLE_HEIGHT / 2 - 0.025,
                          material=mat("bottle", roughness=0.2))
    b.add_cylinder_collision(pose=neck, radius=0.013, half_length=0.025, density=300)
    b.add_cylinder_visual(pose=neck, radius=0.013, half_length=0.025, material=mat("bottle_cap"))
    b.initial_pose = sapien.Pose(p=[-0.5, -2.1, 1.0])
    return b.build(name="bottle")

#: the elongated objects, by the axis of their body frame their length lies along (the pen's
#: capsule: its x)
LONG_AXIS = {"pen": 0}


def long_axis(env, name: str) -> np.ndarray:
    """The true long axis (world, unit) of the elongated object ``name`` in ``env`` (unwrapped)."""
    q = env.objects[name].pose.q[0].cpu().numpy().astype(float)
    return sapien.Pose(q=q.tolist()).to_transformation_matrix()[:3, LONG_AXIS[name]]


def build_pen(scene, mat):
    b = scene.create_actor_builder()
    b.add_capsule_collision(radius=PEN_RADIUS, half_length=PEN_HALF_LENGTH, density=800)
    b.add_capsule_visual(radius=PEN_RADIUS, half_length=PEN_HALF_LENGTH, material=mat("pen", roughness=0.4))
    b.initial_pose = sapien.Pose(p=[0.3, 1.2, 1.0])
    return b.build(name="pen")

def build_box(scene, mat):
    b = scene.create_actor_builder()
    b.add_box_collision(half_size=list(BOX_HALF), density=300)
    b.add_box_visual(half_size=list(BOX_HALF), material=mat("box", roughness=0.8))
    b.initial_pose = sapien.Pose(p=[-0.3, 1.2, 1.0])
    return b.build(name="box")

def build_person(scene):
    """The person: a kinematic upright cylinder with a head, parked out of the flat."""
    b = scene.create_actor_builder()
    body = sapien.Pose(p=[0, 0, PERSON_HEIGHT / 2], q=_Q_X_TO_Z)
    b.add_cylinder_collision(pose=body, radius=PERSON_RADIUS, half_length=PERSON_HEIGHT / 2)
    b.add_cylinder_visual(pose=body, radius=PERSON_RADIUS, half_length=PERSON_HEIGHT / 2 - 0.12,
                          material=material((0.45, 0.25, 0.55), roughness=0.8))
    b.add_sphere_visual(pose=sapien.Pose(p=[0, 0, PERSON_HEIGHT - 0.12]), radius=0.11,
                        material=material((0.85, 0.68, 0.55), roughness=0.8))
    b.initial_pose = sapien.Pose(p=[*PERSON_PARK, 0.0])
    return b.build_kinematic(name="person")
