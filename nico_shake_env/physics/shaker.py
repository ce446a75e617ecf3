"""Stepping the arm and the contents, and logging what the synthesis needs: contacts and the arm's path."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import rollout

from .scene import Scene
from .trajectory import ELBOW_LOW_DEG, ServoPlan

__all__ = ["PhysicsLog", "Shaker", "interior_distance"]

SETTLE_S = 0.5  # after a hand-over the contents fall to rest before the first shake
GRASP_TILT_DEG = 6.0  # the operator's hand-over is never the same: capsule tilt in the fingers
GRASP_OFFSET_M = 0.003
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS  # what rollout returns per step: time, qpos, qvel, ...


@dataclass(frozen=True)
class PhysicsLog:
    """What happened at each of ``steps`` physics steps of ``dt`` seconds.

    Attributes
    ----------
    elbow, wrist, elbow_speed : np.ndarray [shape=(steps,)]
        Joint angles (rad) and the elbow's angular speed (rad/s), as simulated.
    capsule_pos : np.ndarray [shape=(steps, 3)]
        Capsule centre in the head frame (m).
    grain_speed : np.ndarray [shape=(steps, n)]
        Speed of each proxy grain relative to the capsule (m/s).
    contact_step, contact_a, contact_b, contact_force : np.ndarray [shape=(contacts,)]
        Every active contact at every step: its step, the proxy grain indices (``b == -1`` is the shell)
        and the normal force (N).
    """

    dt: float
    elbow: np.ndarray
    wrist: np.ndarray
    elbow_speed: np.ndarray
    capsule_pos: np.ndarray
    grain_speed: np.ndarray
    contact_step: np.ndarray
    contact_a: np.ndarray
    contact_b: np.ndarray
    contact_force: np.ndarray

    @property
    def steps(self) -> int:
        return len(self.elbow)


def interior_distance(points: np.ndarray, radius: float, half_length: float) -> np.ndarray:
    """Signed distance (m) of points (n, 3) in the capsule frame to its interior surface; < 0 is inside."""
    z = np.clip(points[:, 2], -half_length, half_length)
    return np.linalg.norm(points - np.stack([0 * z, 0 * z, z], axis=1), axis=1) - radius


class Shaker:
    """Owns the MuJoCo data of one scene: hand-over (placing the contents) and shaking."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        m = scene.model
        self.data = mujoco.MjData(m)
        lut = np.full(m.ngeom, -2, dtype=np.int64)
        lut[scene.particle_geoms] = np.arange(len(scene.particle_geoms))
        lut[scene.shell_geoms] = -1
        self._geom_lut = lut
        self._lin_dofs = (scene.particle_dof[:, None] + np.arange(3)).ravel()
        self._state_size = mujoco.mj_stateSize(m, _STATE)

    @property
    def wrist_rad(self) -> float:
        return float(self.data.qpos[self.scene.wrist_qpos])

    def handover(self, rng: np.random.Generator) -> None:
        """Hand the capsule over anew: put it in the hand at a random pose, scatter its contents and let them settle."""
        scene, m, d = self.scene, self.scene.model, self.data
        axis_roll = rng.uniform(0, 2 * np.pi)
        tilt = np.radians(rng.normal(0, GRASP_TILT_DEG, size=2))
        q = np.zeros(4)
        mujoco.mju_euler2Quat(q, np.array([tilt[0], tilt[1], axis_roll]), "xyz")
        out = np.zeros(4)
        mujoco.mju_mulQuat(out, scene.capsule_pose[1], q)
        m.body_quat[scene.capsule_body] = out
        m.body_pos[scene.capsule_body] = scene.capsule_pose[0] + rng.normal(0, GRASP_OFFSET_M / 2, size=3)
        mujoco.mj_resetData(m, d)
        d.qpos[scene.elbow_qpos] = np.radians(ELBOW_LOW_DEG)
        d.ctrl[:] = [np.radians(ELBOW_LOW_DEG), 0.0]
        mujoco.mj_kinematics(m, d)
        centre = d.xpos[scene.capsule_body].copy()
        rot = d.xmat[scene.capsule_body].reshape(3, 3).copy()
        for i, local in enumerate(self._scatter(rng)):
            adr = scene.particle_qpos[i]
            d.qpos[adr : adr + 3] = centre + rot @ local
            quat = rng.normal(size=4)
            d.qpos[adr + 3 : adr + 7] = quat / np.linalg.norm(quat)
        mujoco.mj_forward(m, d)
        for _ in range(int(SETTLE_S / m.opt.timestep)):
            mujoco.mj_step(m, d)

    def _scatter(self, rng: np.random.Generator) -> np.ndarray:
        """Non-overlapping random centres (n, 3) for the proxies in the capsule frame."""
        c, shell = self.scene.contents, self.scene.shell
        r = c.proxy_radius
        room_r = max(shell.inner_radius - r, 1e-4)
        box = np.array([room_r, room_r, shell.inner_half_length + room_r])
        for _ in range(200):  # random sequential placement, restarted when it jams
            points: list[np.ndarray] = []
            for _ in range(c.n_proxies * 300):
                p = rng.uniform(-1, 1, size=3) * box
                if interior_distance(p[None], room_r, shell.inner_half_length)[0] <= 0 and all(
                    np.linalg.norm(p - q) >= 2 * r for q in points
                ):
                    points.append(p)
                    if len(points) == c.n_proxies:
                        return np.array(points)
        raise RuntimeError(f"cannot place {c.n_proxies} proxies of radius {r} m in the capsule")

    def grain_positions(self) -> np.ndarray:
        """Proxy centres (n, 3) in the capsule frame."""
        d, s = self.data, self.scene
        rot = d.xmat[s.capsule_body].reshape(3, 3)
        return (d.xpos[s.particle_bodies] - d.xpos[s.capsule_body]) @ rot

    def run(self, plan: ServoPlan) -> PhysicsLog:
        """Track ``plan`` and log every step (the pre-roll included).

        The whole plan runs as one ``mujoco.rollout`` in C, bit for bit what stepping it one ``mj_step`` at a time
        gives; what the synthesis needs is read from the state and the scene's contact sensors afterwards.
        """
        m, d, s = self.scene.model, self.data, self.scene
        steps = len(plan.elbow)
        n = len(s.particle_bodies)
        if steps == 0:
            e = np.zeros(0)
            none = np.zeros(0, np.int64)
            return PhysicsLog(m.opt.timestep, e, e, e, np.zeros((0, 3)), np.zeros((0, n)), none, none, none, e)
        start = d.xpos[s.capsule_body].copy()
        state0 = np.empty(self._state_size)
        mujoco.mj_getState(m, d, state0, _STATE)
        ctrl = np.stack([plan.elbow, plan.wrist], axis=1)[None]
        state, sensors = rollout.rollout(m, d, state0[None], ctrl, initial_warmstart=d.qacc_warmstart[None].copy())
        state, sensors = state[0], sensors[0]
        # rollout leaves ``d`` at the last step but its derived quantities (positions of bodies) one step behind
        mujoco.mj_forward(m, d)
        qpos = state[:, 1 : 1 + m.nq]
        qvel = state[:, 1 + m.nq : 1 + m.nq + m.nv]
        capsule = sensors[:, -3:]
        capsule_vel = np.diff(np.vstack([start, capsule]), axis=0) / m.opt.timestep
        grain_vel = qvel[:, self._lin_dofs].reshape(steps, n, 3)
        grain_speed = np.linalg.norm(grain_vel - capsule_vel[:, None, :], axis=2)
        contacts = sensors[:, :-3].reshape(steps, -1, 4)  # (steps, n + pairs, [found, force xyz])
        force = np.linalg.norm(contacts[:, :, 1:], axis=2)
        k, slot = np.nonzero(contacts[:, :, 0] > 0)
        # a grain first, then the shell (-1) or the lower grain of a pair
        a = np.where(slot < n, slot, s.pairs[np.maximum(slot - n, 0), 1])
        b = np.where(slot < n, -1, s.pairs[np.maximum(slot - n, 0), 0])
        return PhysicsLog(
            dt=m.opt.timestep, elbow=qpos[:, s.elbow_qpos].copy(), wrist=qpos[:, s.wrist_qpos].copy(),
            elbow_speed=qvel[:, s.elbow_qpos].copy(), capsule_pos=capsule.copy(), grain_speed=grain_speed,
            contact_step=k.astype(np.int64), contact_a=a.astype(np.int64), contact_b=b.astype(np.int64),
            contact_force=force[k, slot],
        )
