"""The MuJoCo model of one capsule: the arm of ``assets/nico_arm``, a hollow shell, and its contents.

MuJoCo collides meshes as convex hulls, so the hollow shell is built from box staves: a ring of staves for
the cylinder and two rings plus a plate for each hemispherical end. Free joints must sit at the top level,
so the contents are world bodies that the caller places inside the shell.

Fills of many grains are simulated as at most ``max_proxies`` proxy grains that carry the fill's whole mass
and (up to a packing limit) its solid volume; :class:`Contents` says how many real grains each proxy stands
for, and the synthesis renders that many impacts for each of its collisions. Proxies are spheres of the
grain's bounding size: MuJoCo's sphere-box contacts are analytic and stable, while thin boxes and discs
against the staves made the solver blow up (measured); the grain's real shape enters through its sound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..capsules import CAPSULE_SHELL, Capsule, MaterialModel, ShellModel
from ..package_data import asset_path

__all__ = ["SCENE_XML", "Contents", "Scene", "build_scene", "plan_contents"]

SCENE_XML = asset_path("nico_arm", "scene.xml")
WALL = 0.012  # collision wall thickness (m): thicker than the real 1 mm so no grain can tunnel in a 3 ms step
# Staves in the cylinder's ring and in each latitude band of an end. Fewer staves mean fewer contacts per
# grain (each touches the staves it overlaps). Measured on gravel-2: 122 staves 117 us a step, these 66 104 us.
SHELL_RING = 12
SHELL_BANDS = (12, 9, 6)
MAX_FILL = 0.18  # the proxies' bounding spheres take at most this share of the interior, so they can move
GRANULAR_PROXIES = 6
MAX_PROXIES = 8

# 3 ms steps, as scene.xml says (set here so that the contact time constant below follows it): a shake costs 1.7x
# fewer CPU seconds than with 2 ms steps. Against 2 ms, at 0 degrees the impacts' count stays within 12 % and their
# summed speed within 10 %; at 90 degrees there are up to 22 % more, with up to 37 % more summed speed (coins, stone,
# rice, plastic). At 3 ms a light herbs proxy left 8 mm walls at 0 degrees, 2 Hz (measured); WALL's 12 mm keep every
# grain in (benchmarks/containment.py, 0 escapes in 330 runs), and 4 ms steps lose a gravel proxy even behind 14 mm.
TIMESTEP_S = 0.003
# Contact dynamics: MuJoCo's timeconst must be at least two steps. Contacts are critically damped: with
# an underdamped ratio (which would give the grains their restitution) a resting pile never came to rest
# and gained energy until grains left the shell (measured: 0.1-0.4 m/s jitter at ratio 0.3, none at 1).
# A material's restitution enters through the impulse of its impacts in the synthesis instead.
CONTACT_SOLREF = (2 * TIMESTEP_S, 1.0)


@dataclass(frozen=True)
class Contents:
    """The simulated grains of one fill."""

    material: MaterialModel
    n_proxies: int
    grains_per_proxy: float
    proxy_mass: float  # kg
    proxy_radius: float  # m


@dataclass
class Scene:
    """A compiled model and the ids the simulation reads."""

    model: mujoco.MjModel
    contents: Contents
    shell: ShellModel
    capsule_body: int
    capsule_pose: tuple[np.ndarray, np.ndarray]  # nominal (pos, quat) in the hand; hand-overs vary it
    particle_bodies: np.ndarray  # (n,) body ids
    particle_geoms: np.ndarray  # (n,) geom ids
    particle_qpos: np.ndarray  # (n,) qpos address of each free joint
    particle_dof: np.ndarray  # (n,) dof address of each free joint
    shell_geoms: np.ndarray  # geom ids of the staves
    elbow_qpos: int
    wrist_qpos: int
    pairs: np.ndarray  # (n (n-1) / 2, 2) the proxy pairs whose contact sensors follow the shell's in sensordata


def plan_contents(capsule: Capsule, *, max_proxies: int = MAX_PROXIES, shell: ShellModel = CAPSULE_SHELL) -> Contents:
    """Choose the proxy grains for ``capsule``: count, mass, size."""
    m = capsule.model
    n_real = m.grain_count(capsule.weight_g)
    n = GRANULAR_PROXIES if m.granular else min(n_real, max_proxies)
    per_proxy = n_real / n
    mass = capsule.weight_g * 1e-3 / n
    solid = per_proxy * m.grain_mass / m.density  # m^3 of real grains one proxy stands for
    radius = max((3 * solid / (4 * math.pi)) ** (1 / 3), _bounding_radius(m.shape, np.asarray(m.grain_size)))
    radius = min(radius, (MAX_FILL * shell.inner_volume / n * 3 / (4 * math.pi)) ** (1 / 3))
    return Contents(m, n, per_proxy, mass, radius)


def _bounding_radius(shape: str, size: np.ndarray) -> float:
    """Radius of the sphere around a grain: sizes as MuJoCo's (radius; radius, half-height; half-sizes)."""
    if shape == "sphere":
        return float(size[0])
    if shape == "cylinder":
        return float(math.hypot(size[0], size[1]))
    return float(np.linalg.norm(size))


def _add_shell(
    body: mujoco.MjsBody, shell: ShellModel, *, n_ring: int = SHELL_RING, bands: tuple[int, ...] = SHELL_BANDS
) -> None:
    """Overlapping staves whose inner faces lie on the capsule's interior surface (axis z, centred)."""
    r, h, t = shell.inner_radius, shell.inner_half_length, WALL

    def stave(centre, normal, tangent, half_w, half_l):
        normal = np.asarray(normal, float) / np.linalg.norm(normal)
        tangent = np.asarray(tangent, float)
        tangent = tangent - normal * (normal @ tangent)
        tangent /= np.linalg.norm(tangent)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.column_stack([normal, tangent, np.cross(normal, tangent)]).ravel())
        g = body.add_geom()
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = [t / 2, half_w, half_l]
        g.pos = np.asarray(centre) + normal * t / 2
        g.quat = quat
        g.contype, g.conaffinity, g.group = 2, 0, 3
        g.mass = 0.0005
        g.rgba = [0.9, 0.9, 0.9, 0.2]

    overlap = 1.25  # neighbouring staves overlap, so no gap opens where they meet
    for i in range(n_ring):  # the cylinder
        a = 2 * math.pi * i / n_ring
        n = (math.cos(a), math.sin(a), 0.0)
        stave(np.array(n) * r, n, (-math.sin(a), math.cos(a), 0.0),
              (r + t) * math.tan(math.pi / n_ring) * overlap, h + 0.003)
    band = math.radians(72.0 / len(bands))  # the hemispherical ends: latitude bands to 72 deg, a plate above
    for side in (1.0, -1.0):
        for j, count in enumerate(bands):
            phi = band * (j + 0.5)
            for i in range(count):
                a = 2 * math.pi * (i + 0.5 * (j % 2)) / count
                n = np.array([math.cos(phi) * math.cos(a), math.cos(phi) * math.sin(a), side * math.sin(phi)])
                half_w = (r + t) * math.cos(phi - band / 2) * math.tan(math.pi / count) * overlap
                stave(np.array([0, 0, side * h]) + n * r, n, (-math.sin(a), math.cos(a), 0.0), half_w,
                      (r + t) * math.tan(band / 2) * overlap)
        plate = (r + t) * math.cos(len(bands) * band) * overlap
        stave((0, 0, side * (h + r)), (0, 0, side), (1, 0, 0), plate, plate)


def _add_particles(spec: mujoco.MjSpec, contents: Contents) -> None:
    m = contents.material
    for i in range(contents.n_proxies):
        body = spec.worldbody.add_body(name=f"grain_{i}", pos=[0, 0, 1 + 0.05 * i])
        body.add_freejoint(name=f"grain_{i}")
        g = body.add_geom(name=f"grain_{i}")
        g.type = mujoco.mjtGeom.mjGEOM_SPHERE
        g.size = [contents.proxy_radius, 0, 0]
        g.mass = contents.proxy_mass
        g.contype, g.conaffinity = 1, 3
        g.friction = [m.friction, 0.005, 0.0001]
        g.solref = list(CONTACT_SOLREF)
        g.rgba = [0.8, 0.6, 0.3, 1.0]


def _add_sensors(spec: mujoco.MjSpec, n: int) -> np.ndarray:
    """Contact sensors MuJoCo evaluates inside its step, so a shake runs as one C rollout with no Python per step.

    Sensordata per step, 4 values a contact sensor: for each proxy the number of its contacts with the shell and
    their net force (world frame, N), then the same for every proxy pair, then the capsule's position (3).
    Returns the pairs (i, j), i < j, in sensor order.
    """
    data = (1 << mujoco.mjtConDataField.mjCONDATA_FOUND.value) | (1 << mujoco.mjtConDataField.mjCONDATA_FORCE.value)
    netforce = 3  # mjtConDataReduce: the sum over all matching contacts, in the world frame
    contact = dict(type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_GEOM, intprm=[data, netforce, 1])
    for i in range(n):
        spec.add_sensor(name=f"shell_{i}", objname=f"grain_{i}", reftype=mujoco.mjtObj.mjOBJ_BODY, refname="capsule",
                        **contact)
    pairs = np.array([(i, j) for i in range(n) for j in range(i + 1, n)], dtype=np.int64).reshape(-1, 2)
    for i, j in pairs:
        spec.add_sensor(name=f"pair_{i}_{j}", objname=f"grain_{i}", reftype=mujoco.mjtObj.mjOBJ_GEOM,
                        refname=f"grain_{j}", **contact)
    spec.add_sensor(name="capsule_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=mujoco.mjtObj.mjOBJ_BODY,
                    objname="capsule")
    return pairs


def build_scene(capsule: Capsule, *, shell: ShellModel = CAPSULE_SHELL, max_proxies: int = MAX_PROXIES) -> Scene:
    """Compile the scene for ``capsule``; its contents still have to be placed (see ``physics.shaker``)."""
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    spec.option.timestep = TIMESTEP_S
    _add_shell(spec.body("capsule"), shell)
    contents = plan_contents(capsule, max_proxies=max_proxies, shell=shell)
    _add_particles(spec, contents)
    pairs = _add_sensors(spec, contents.n_proxies)
    model = spec.compile()
    grains = [model.body(f"grain_{i}") for i in range(contents.n_proxies)]
    capsule_body = model.body("capsule").id
    return Scene(
        model=model,
        contents=contents,
        shell=shell,
        capsule_body=capsule_body,
        capsule_pose=(model.body_pos[capsule_body].copy(), model.body_quat[capsule_body].copy()),
        particle_bodies=np.array([b.id for b in grains]),
        particle_geoms=np.array([model.geom(f"grain_{i}").id for i in range(contents.n_proxies)]),
        particle_qpos=np.array([model.jnt_qposadr[b.jntadr[0]] for b in grains]),
        particle_dof=np.array([model.jnt_dofadr[b.jntadr[0]] for b in grains]),
        shell_geoms=np.flatnonzero((model.geom_bodyid == capsule_body) & (model.geom_contype == 2)),
        elbow_qpos=int(model.jnt_qposadr[model.joint("l_elbow_y").id]),
        wrist_qpos=int(model.jnt_qposadr[model.joint("l_wrist_z").id]),
        pairs=pairs,
    )
