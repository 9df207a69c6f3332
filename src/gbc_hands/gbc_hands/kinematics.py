"""Hand kinematics on MuJoCo: couplings, forward kinematics, pad Jacobians, fingertip IK.

MuJoCo compiles the URDF's tree (`mj_kinematics`, `mj_jac`); GBC adds only what MuJoCo
does not do for a URDF: the couplings (URDF <mimic> plus the YAML's), as one linear map
from the actuated joints to every moving joint, `full = coupling @ actuated + offset`.
All poses here are in the wrist link's frame.

MuJoCo was chosen over pytorch-kinematics: the search needs one finger's FK and Jacobian
at a time inside a sequential, data-dependent loop (a few microseconds per MuJoCo call),
where torch's per-call overhead is larger than the whole computation; pytorch-kinematics
also ignores mimic joints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gbc_common.errors import ErrorCode, GbcError
from gbc_common.headless import import_mujoco
from gbc_hands.spec import HandSpec
from gbc_hands.urdf import MOVING_TYPES, UrdfModel, parse_urdf

mujoco = import_mujoco()

IK_ITERATIONS = 60
IK_DAMPING = 1e-5  # damped least squares lambda^2, in m^2
_DAMPING = IK_DAMPING * np.eye(3)
PINV_RCOND = 1e-15  # numpy.linalg.pinv's default cut-off, relative to the largest singular value
IK_TOLERANCE = 2e-4  # m: stop once the pad is this close
NORMAL_GAIN = 0.3  # step on the pad-normal error, in the position task's null space


@dataclass
class IkResult:
    actuated: np.ndarray  # (A,) joint values, within limits
    residual: float  # m, pad point to target
    normal_angle: float  # rad, between the pad normal and the wanted one
    iterations: int


def pseudo_inverse(matrix: np.ndarray) -> np.ndarray:
    """numpy.linalg.pinv of a small matrix, the same operations without its general-purpose
    wrapper (a third of an IK step's time)."""
    if matrix.size == 0:
        return np.zeros(matrix.shape[::-1])
    u, singular, vt = np.linalg.svd(matrix, full_matrices=False)
    large = singular > PINV_RCOND * singular[0]  # svd sorts them, largest first
    inverse = np.zeros_like(singular)
    inverse[large] = 1.0 / singular[large]
    return vt.T @ (inverse[:, None] * u.T)


def _fail(spec: HandSpec, message: str) -> GbcError:
    return GbcError(ErrorCode.INVALID_PARAMETER, f"hand {spec.name} ({spec.urdf.name}): {message}")


LINK_POSE_CACHE = 64  # postures whose link poses HandModel.link_poses keeps


class HandModel:
    """A hand: its spec, URDF facts and MuJoCo model, checked against each other."""

    def __init__(self, spec: HandSpec) -> None:
        self.spec = spec
        self.urdf: UrdfModel = parse_urdf(spec.urdf)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.urdf.text)
        except ValueError as error:
            raise _fail(spec, f"MuJoCo cannot compile the URDF: {error}") from error
        self.data = mujoco.MjData(self.model)
        self._check_names()
        self.moving_joints = [n for n, j in self.urdf.joints.items() if j.kind in MOVING_TYPES]
        self.coupling, self.coupling_offset = self._coupling_map()
        self.lower = np.array([self.urdf.joints[j].lower for j in spec.actuated_joints])
        self.upper = np.array([self.urdf.joints[j].upper for j in spec.actuated_joints])
        self.full_lower = np.array([self.urdf.joints[j].lower for j in self.moving_joints])
        self.full_upper = np.array([self.urdf.joints[j].upper for j in self.moving_joints])
        self._qpos = np.array([self.model.jnt_qposadr[self._joint_id(j)] for j in self.moving_joints])
        dof = np.array([self.model.jnt_dofadr[self._joint_id(j)] for j in self.moving_joints], dtype=int)
        # d(dof velocities)/d(actuated): a Jacobian's columns map to the actuated joints in one product.
        self._dof_coupling = np.zeros((self.model.nv, self.coupling.shape[1]))
        np.add.at(self._dof_coupling, dof, self.coupling)
        self.wrist_body = self._body_id(spec.wrist_link)
        # A wrist on a joint chain moves with it: pad velocities are then taken relative to it.
        self._wrist_moves = self._moves(self.wrist_body)
        self.tip_bodies = [self._body_id(f.tip_link) for f in spec.fingers]
        for name, posture in spec.postures.items():
            values = spec.posture(name)
            if not self.within_limits(values):
                raise _fail(spec, f"posture {name!r} {posture} is outside the joint limits")
        self.finger_joints = self._finger_joints()
        self.joint_links = self._joint_links()
        self._link_pose_cache: dict[bytes, dict[str, np.ndarray]] = {}

    def _moves(self, body: int) -> bool:
        """Whether a joint lies between the world and `body`."""
        while body > 0:
            if self.model.body_jntnum[body] > 0:
                return True
            body = int(self.model.body_parentid[body])
        return False

    def _joint_id(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def _body_id(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)

    def _check_names(self) -> None:
        spec = self.spec
        for link in [spec.wrist_link] + [f.tip_link for f in spec.fingers]:
            if link not in self.urdf.links or self._body_id(link) < 0:
                raise _fail(spec, f"link {link!r} named in the YAML is not in the URDF")
        coupled = [c.joint for c in spec.couplings] + [c.source for c in spec.couplings]
        for joint in list(spec.actuated_joints) + coupled:
            if joint not in self.urdf.joints:
                raise _fail(spec, f"joint {joint!r} named in the YAML is not in the URDF")
            if self.urdf.joints[joint].kind not in MOVING_TYPES:
                raise _fail(spec, f"joint {joint!r} is {self.urdf.joints[joint].kind}, not a moving joint")
        for joint in spec.actuated_joints:
            if self.urdf.joints[joint].mimic is not None:
                raise _fail(spec, f"actuated joint {joint!r} is a URDF mimic joint")
            limits = self.urdf.joints[joint]
            if not limits.lower < limits.upper:
                raise _fail(spec, f"joint {joint!r} has empty limits [{limits.lower}, {limits.upper}]")

    def _coupling_map(self) -> tuple[np.ndarray, np.ndarray]:
        """(J, A) matrix and (J,) offset: every moving joint as a function of the actuated."""
        spec = self.spec
        rules = {j.name: j.mimic for j in self.urdf.joints.values() if j.mimic is not None}
        rules.update({c.joint: (c.source, c.ratio, c.offset) for c in spec.couplings})
        actuated = {j: i for i, j in enumerate(spec.actuated_joints)}
        rows: dict[str, tuple[np.ndarray, float]] = {}

        def resolve(joint: str, depth: int = 0) -> tuple[np.ndarray, float]:
            if depth > len(self.moving_joints):
                raise _fail(spec, f"the couplings of joint {joint!r} form a cycle")
            if joint in actuated:
                row = np.zeros(len(actuated))
                row[actuated[joint]] = 1.0
                return row, 0.0
            if joint not in rules:
                return np.zeros(len(actuated)), 0.0  # passive and uncoupled: held at 0
            source, ratio, offset = rules[joint]
            if source not in self.urdf.joints:
                raise _fail(spec, f"joint {joint!r} mimics {source!r}, which is not in the URDF")
            if joint not in rows:
                row, base = resolve(source, depth + 1)
                rows[joint] = (ratio * row, ratio * base + offset)
            return rows[joint]

        resolved = [resolve(j) for j in self.moving_joints]
        return np.array([r for r, _ in resolved]), np.array([b for _, b in resolved])

    def _finger_joints(self) -> list[np.ndarray]:
        """Per finger, the actuated joints that move its pad (by a finite-difference probe)."""
        open_posture = self.spec.posture("open")
        base = self.pad_frames(open_posture)[0]
        moved = np.zeros((len(self.spec.fingers), len(open_posture)), dtype=bool)
        for k in range(len(open_posture)):
            probe = open_posture.copy()
            probe[k] += 1e-3 if probe[k] + 1e-3 <= self.upper[k] else -1e-3
            moved[:, k] = np.linalg.norm(self.pad_frames(probe)[0] - base, axis=1) > 1e-9
        for i, finger in enumerate(self.spec.fingers):
            if not moved[i].any():
                raise _fail(self.spec, f"no actuated joint moves finger {finger.name!r}")
        return [np.flatnonzero(row) for row in moved]

    def _joint_links(self) -> list[frozenset[str]]:
        """Per actuated joint, the URDF links it moves (by a probe from the open posture, as
        `_finger_joints`): once per hand, since a grasp search asks it for every finger."""
        open_posture = self.spec.posture("open")
        links = list(self.urdf.links)
        still = self.link_poses_of(open_posture, links)
        moved = []
        for k in range(len(open_posture)):
            probe = open_posture.copy()
            probe[k] += 1e-2 if probe[k] + 1e-2 <= self.upper[k] else -1e-2
            poses = self.link_poses_of(probe, links)
            moved.append(frozenset(name for name in links if not np.allclose(poses[name], still[name])))
        return moved

    def full_positions(self, actuated: np.ndarray) -> np.ndarray:
        """Every moving joint's value (order of `moving_joints`)."""
        return self.coupling @ np.asarray(actuated, dtype=np.float64) + self.coupling_offset

    def within_limits(self, actuated: np.ndarray, tolerance: float = 1e-9) -> bool:
        full = self.full_positions(actuated)
        return bool(np.all(full >= self.full_lower - tolerance)
                    and np.all(full <= self.full_upper + tolerance))

    def clip(self, actuated: np.ndarray) -> np.ndarray:
        return np.clip(actuated, self.lower, self.upper)

    def _forward(self, actuated: np.ndarray) -> None:
        self.data.qpos[self._qpos] = self.full_positions(actuated)
        mujoco.mj_kinematics(self.model, self.data)

    def _wrist_inverse(self) -> tuple[np.ndarray, np.ndarray]:
        rotation = self.data.xmat[self.wrist_body].reshape(3, 3)
        return rotation.T, self.data.xpos[self.wrist_body]

    def link_poses(self, actuated: np.ndarray) -> dict[str, np.ndarray]:
        """4x4 pose of every URDF link in the wrist frame (read-only arrays: a search asks
        the same few postures for every wrist pose it tries, so the last
        LINK_POSE_CACHE postures' answers are kept)."""
        key = np.asarray(actuated, dtype=np.float64).tobytes()
        poses = self._link_pose_cache.get(key)
        if poses is None:
            poses = self.link_poses_of(actuated, self.urdf.links)
            for pose in poses.values():
                pose.setflags(write=False)
            if len(self._link_pose_cache) >= LINK_POSE_CACHE:
                self._link_pose_cache.pop(next(iter(self._link_pose_cache)))
            self._link_pose_cache[key] = poses
        return dict(poses)

    def link_poses_of(self, actuated: np.ndarray, links: list[str]) -> dict[str, np.ndarray]:
        """4x4 poses of some links in the wrist frame (cheaper than all of them)."""
        self._forward(actuated)
        rotation_t, origin = self._wrist_inverse()
        poses = {}
        for link in links:
            body = self._body_id(link)
            pose = np.eye(4)
            pose[:3, :3] = rotation_t @ self.data.xmat[body].reshape(3, 3)
            pose[:3, 3] = rotation_t @ (self.data.xpos[body] - origin)
            poses[link] = pose
        return poses

    def pad_frames(self, actuated: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pad points and outward pad normals (F, 3) each, in the wrist frame."""
        self._forward(actuated)
        rotation_t, origin = self._wrist_inverse()
        points, normals = [], []
        for finger, body in zip(self.spec.fingers, self.tip_bodies, strict=False):
            rotation = self.data.xmat[body].reshape(3, 3)
            points.append(rotation_t @ (self.data.xpos[body] + rotation @ finger.pad_point - origin))
            normals.append(rotation_t @ rotation @ finger.pad_normal)
        return np.array(points), np.array(normals)

    def pad_jacobian(
        self, actuated: np.ndarray, finger: int, local_point: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pad point (or `local_point` of the tip link), pad normal, d point/d actuated (3, A),
        d normal/d actuated (3, A), in the wrist frame."""
        self._forward(actuated)
        mujoco.mj_comPos(self.model, self.data)  # mj_jac reads the com-based dof axes
        body = self.tip_bodies[finger]
        spec = self.spec.fingers[finger]
        rotation = self.data.xmat[body].reshape(3, 3)
        local = spec.pad_point if local_point is None else local_point
        point_world = self.data.xpos[body] + rotation @ local
        normal_world = rotation @ spec.pad_normal
        jacp = np.empty((3, self.model.nv))  # mj_jac writes every entry
        jacr = np.empty((3, self.model.nv))
        mujoco.mj_jac(self.model, self.data, jacp, jacr, point_world, body)
        if self._wrist_moves:
            wrist_p = np.empty((3, self.model.nv))
            wrist_r = np.empty((3, self.model.nv))
            mujoco.mj_jac(self.model, self.data, wrist_p, wrist_r, point_world, self.wrist_body)
            jacp, jacr = jacp - wrist_p, jacr - wrist_r
        rotation_t, origin = self._wrist_inverse()
        joint_p = jacp @ self._dof_coupling
        joint_r = jacr @ self._dof_coupling
        # Each column's rate w crossed with the normal n: w x n = -[n]x w (one product, where
        # np.cross and row-by-row products cost more for 3 rows).
        n0, n1, n2 = normal_world
        normal_rate = np.array(((0.0, n2, -n1), (-n2, 0.0, n0), (n1, -n0, 0.0))) @ joint_r
        return (
            rotation_t @ (point_world - origin),
            rotation_t @ normal_world,
            rotation_t @ joint_p,
            rotation_t @ normal_rate,
        )

    def solve_finger(
        self,
        finger: int,
        target: np.ndarray,
        target_normal: np.ndarray,
        start: np.ndarray,
        free: np.ndarray | None = None,
        iterations: int = IK_ITERATIONS,
        local_point: np.ndarray | None = None,
    ) -> IkResult:
        """Move `free` actuated joints (default: the finger's) so its pad reaches `target`.

        Position first (damped least squares), the pad normal toward `target_normal` in the
        position task's null space; joints clamped to their limits every step.
        """
        free = self.finger_joints[finger] if free is None else np.asarray(free)
        lower, upper = self.lower[free], self.upper[free]
        identity = np.eye(free.size)
        actuated = self.clip(np.array(start, dtype=np.float64))
        target = np.asarray(target, dtype=np.float64)
        target_normal = np.asarray(target_normal, dtype=np.float64)
        residual = best = np.inf
        stalled = used = 0
        for _ in range(iterations):
            used += 1
            point, normal, jac_p, jac_n = self.pad_jacobian(actuated, finger, local_point)
            error = target - point
            residual = float(np.sqrt(error @ error))
            if residual < IK_TOLERANCE:
                break
            # Pinned against a limit or out of reach: stop once it no longer gets closer.
            stalled = stalled + 1 if residual > 0.99 * best else 0
            best = min(best, residual)
            if stalled >= 3:
                break
            jp = jac_p[:, free]
            inverse = np.linalg.solve(jp @ jp.T + _DAMPING, jp).T  # jp^T (jp jp^T + lambda^2)^-1
            step = inverse @ error
            if local_point is None:  # a flat pad also turns to face the surface
                null = identity - inverse @ jp
                step += NORMAL_GAIN * null @ (pseudo_inverse(jac_n[:, free]) @ (target_normal - normal))
            actuated[free] = np.minimum(np.maximum(actuated[free] + step, lower), upper)
        point, normal, _, _ = self.pad_jacobian(actuated, finger, local_point)
        residual = float(np.linalg.norm(target - point))
        cosine = float(np.clip(normal @ target_normal, -1.0, 1.0))
        return IkResult(actuated, residual, float(np.arccos(cosine)), used)
