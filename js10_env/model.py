"""The controller's own analytic model of the arm, computed with Pinocchio.

:class:`AnalyticModel` wraps a Pinocchio model loaded from the nominal MJCF of
:mod:`js10_env.arm` and returns, for a state (q, qdot), everything the operational-space
controller needs in one :class:`ModelState`: the operational point's pose and twist, its
Jacobian J (LOCAL_WORLD_ALIGNED, thesis eq. 3.9-3.11), Jdot qdot, the joint-space mass matrix
A(q) (eq. 3.22), its inverse, b(q, qdot) (eq. 3.24) and g(q) (eq. 3.26). The operational-space
quantities Lambda, mu, p (eq. 3.38-3.40) are computed from these in
:mod:`js10_env.control.osc`, which never touches a simulator.

Pinocchio's model is evaluated either by Pinocchio itself (``dynamics="pinocchio"``:
``computeAllTerms`` and its accessors) or, for a serial chain of z-revolute joints such as
the JS-10, by the compiled kernel :func:`js10_env.chain.chain_terms` on the same model's
parameters (``dynamics="compiled"``, the default where numba is installed), which the env's
compiled physics loop calls without going through Python. The two agree to about 1e-15
(checked when the model is built, and by the tests).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pinocchio as pin

from js10_env.arm import TOOL_TIP_SITE, ArmSpec, write_model_file
from js10_env.chain import ChainParameters, chain_scratch_size, chain_terms
from js10_env.control.kernels import HAVE_NUMBA, pack_model_state
from js10_env.errors import ConfigError, InputError, ModelFileError

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass
class ModelState:
    """Model quantities at one state; arrays are owned by the caller after ``update`` (unless
    it passes the state back as ``update(..., out=state)``, which overwrites them).

    Twist and Jacobian rows are (linear; angular) in the world frame, about the operational point.
    """

    q: np.ndarray
    qd: np.ndarray
    position: np.ndarray
    """Operational point position (3,)."""
    rotation: np.ndarray
    """Operational frame orientation (3, 3), columns are its axes in the world frame."""
    twist: np.ndarray
    """Linear and angular velocity of the operational frame (6,) = J qdot."""
    jacobian: np.ndarray
    """J (6, n), eq. 3.11 in LOCAL_WORLD_ALIGNED."""
    jdot_qdot: np.ndarray
    """Jdot qdot (6,): the operational acceleration at qddot = 0."""
    mass_matrix: np.ndarray
    """A(q) (n, n), symmetric, rotor inertias included (eq. 3.22)."""
    mass_matrix_inv: np.ndarray
    """A(q)^-1 (n, n)."""
    coriolis: np.ndarray
    """b(q, qdot) (n,), centrifugal and Coriolis torques (eq. 3.24)."""
    gravity: np.ndarray
    """g(q) (n,), gravity torques (eq. 3.26)."""


_STATE_FIELDS = tuple(f.name for f in fields(ModelState))

PinocchioTerms = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(pose (4, 4), J (6, n), A's upper triangle (n, n), nle (n,), g (n,), Jdot qdot (6,))."""


class AnalyticModel:
    """Pinocchio model of an :class:`ArmSpec` arm, evaluated at an operational frame.

    Args:
        spec: the arm; its nominal MJCF (no plant effects) is what Pinocchio loads.
        frame: the operational frame, a site of the MJCF (``tool_tip``, ``flange``, ...).
        model_file: load this MJCF instead of generating one from ``spec``.
        backend: ``auto`` (numba if installed), ``numba`` or ``numpy``; the same quantities.
        dynamics: who evaluates the model in :meth:`terms`: ``pinocchio``, ``compiled``
            (:func:`~js10_env.chain.chain_terms` on Pinocchio's parameters; needs numba and a
            serial chain of z-revolute joints) or ``auto`` (compiled where it applies).
    """

    def __init__(self, spec: ArmSpec, frame: str = TOOL_TIP_SITE, model_file: Path | None = None, backend: str = "auto", dynamics: str = "auto") -> None:
        if backend not in ("auto", "numba", "numpy"):
            raise ConfigError(f"backend must be 'auto', 'numba' or 'numpy', got {backend!r}")
        if backend == "numba" and not HAVE_NUMBA:
            raise ConfigError("backend='numba' needs numba installed (and JS10_NO_NUMBA unset)")
        if dynamics not in ("auto", "compiled", "pinocchio"):
            raise ConfigError(f"dynamics must be 'auto', 'compiled' or 'pinocchio', got {dynamics!r}")
        self.backend = "numba" if backend == "auto" and HAVE_NUMBA else ("numpy" if backend == "auto" else backend)
        """``numba``: :meth:`update` post-processes Pinocchio's outputs in a compiled kernel."""
        path = Path(model_file) if model_file is not None else write_model_file(spec)
        if not path.is_file():
            raise ModelFileError(f"model_file {str(path)!r} does not exist")
        self.spec = spec
        self.model = pin.buildModelFromMJCF(str(path))
        self.data = self.model.createData()
        self.nv = self.model.nv
        self.frame_ids: dict[str, int] = {f.name: i for i, f in enumerate(self.model.frames)}
        self.frame = frame
        self.frame_id = self.frame_id_of(frame)
        self._zero = np.zeros(self.nv)
        rows, cols = np.triu_indices(self.nv, 1)
        self._upper_flat = rows * self.nv + cols  # flat indices of the strict upper triangle
        self._lower_flat = cols * self.nv + rows  # and of its mirror image
        n = self.nv
        self._terms_out = (np.empty((4, 4)), np.empty((6, n)), np.empty((n, n)), np.empty(n), np.empty(n), np.empty(6))
        self._chain_scratch = np.empty(chain_scratch_size(n))  # the compiled kernels' working arrays
        self._inverse_scratch = np.empty((2, n, n))
        self.chain: ChainParameters | None = self._compiled_chain(dynamics == "compiled") if dynamics != "pinocchio" else None
        """The chain's parameters for :func:`~js10_env.chain.chain_terms` (compiled dynamics only)."""
        self._chain_args = self.chain.args() if self.chain is not None else ()
        self.dynamics = "compiled" if self.chain is not None else "pinocchio"
        """Who evaluates the model in :meth:`terms`: ``compiled`` or ``pinocchio``."""

    def _compiled_chain(self, required: bool) -> ChainParameters | None:
        """The chain for compiled dynamics, after checking the kernel against Pinocchio at a few
        fixed states (to 1e-9 relative); None (or, if ``required``, an error naming why) where
        it does not apply."""
        why, chain = "", None
        if not HAVE_NUMBA or self.backend != "numba":
            why = "needs numba and backend='numba'"
        elif (chain := ChainParameters.from_pinocchio(self.model, self.frame_id)) is None:
            why = "needs a serial chain of z-revolute joints without joint damping or friction"
        else:
            n, out = self.nv, self._terms_out
            for k in range(3):
                q, qd = np.sin(np.arange(n) * (1.3 + k) + k), np.cos(np.arange(n) * (0.7 + k)) * (1 + k)
                reference = self._pinocchio_terms(q, qd)
                chain_terms(q, qd, *chain.args(), *out, self._chain_scratch)
                for name, ref, got in zip(("pose", "J", "A", "nle", "g", "Jdot qdot"), reference, out, strict=True):
                    ref = np.triu(ref) + np.triu(ref, 1).T if name == "A" else ref
                    if np.abs(ref - got).max() > 1e-9 * max(1.0, float(np.abs(ref).max())):
                        why = f"the compiled {name} differs from Pinocchio's at q = {q.round(3).tolist()}"
        if why and required:
            raise ConfigError(f"dynamics='compiled' {why}")
        return None if why else chain

    def frame_id_of(self, name: str) -> int:
        """Pinocchio frame index of a site or body; raises naming the frame if unknown."""
        if name not in self.frame_ids:
            known = sorted(n for n in self.frame_ids if n != "universe")
            raise InputError(f"frame {name!r} is not in the model; known frames: {known}")
        return self.frame_ids[name]

    def check_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        for name, value in (("q", q), ("qd", qd)):
            if value.shape != (self.nv,):
                raise InputError(f"{name} must have shape ({self.nv},), got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise InputError(f"{name} must be finite, got {value}")

    def update(self, q: np.ndarray, qd: np.ndarray, check: bool = True, out: ModelState | None = None) -> ModelState:
        """All model quantities at (q, qd) for the operational frame (one pass of :meth:`terms`).

        ``out``: a state from an earlier ``update`` of this model, overwritten with the new
        quantities and returned (its arrays are reused where they can be) instead of a new state;
        the env's physics loop keeps one, which saves allocating and boxing seven arrays a step.
        """
        if check:
            q, qd = np.array(q, dtype=float), np.array(qd, dtype=float)
            self.check_state(q, qd)
        if self.backend == "numba":  # the kernel copies q and qd into the state
            return self.pack(q, qd, self.terms(q, qd), out)
        model, data = self.model, self.data
        # the state keeps q and qd: copy the caller's (MjData.qpos is live)
        if out is not None:
            out.q[:] = q
            out.qd[:] = qd
            q, qd = out.q, out.qd
        elif not check:
            q, qd = q.copy(), qd.copy()
        pose, jac, _, _, _, jdot_qdot = self.terms(q, qd)
        mass = data.M.copy()
        flat = mass.reshape(-1)
        flat[self._lower_flat] = flat[self._upper_flat]  # crba fills only the upper triangle
        mass_inv = pin.computeMinverse(model, data, q).copy()
        flat = mass_inv.reshape(-1)
        flat[self._lower_flat] = flat[self._upper_flat]
        grav = data.g.copy()
        state = ModelState(
            q=q,
            qd=qd,
            position=pose[:3, 3],
            rotation=pose[:3, :3],
            twist=jac.dot(qd),
            jacobian=jac,
            jdot_qdot=jdot_qdot,
            mass_matrix=mass,
            mass_matrix_inv=mass_inv,
            coriolis=data.nle - grav,
            gravity=grav,
        )
        if out is None:
            return state
        for name in _STATE_FIELDS:
            setattr(out, name, getattr(state, name))
        return out

    def terms(self, q: np.ndarray, qd: np.ndarray) -> PinocchioTerms:
        """One pass of Pinocchio at (q, qd), unchecked: the operational frame's pose (4, 4) and
        J (6, n), A(q) (its upper triangle is what counts: ``crba`` fills only that), nle = b + g,
        g and Jdot qdot (kinematics at qddot = 0, so the frame's classical acceleration is Jdot
        qdot). Pinocchio's own arrays, or the compiled kernel's (:attr:`dynamics`): valid until
        the next pass. :meth:`update` is this plus :meth:`pack`."""
        if self.chain is not None:
            out = self._terms_out
            chain_terms(q, qd, *self._chain_args, *out, self._chain_scratch)
            return out
        return self._pinocchio_terms(q, qd)

    def _pinocchio_terms(self, q: np.ndarray, qd: np.ndarray) -> PinocchioTerms:
        model, data, fid = self.model, self.data, self.frame_id
        pin.computeAllTerms(model, data, q, qd)
        pose = pin.updateFramePlacement(model, data, fid).homogeneous
        jdot_qdot = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector
        return pose, pin.getFrameJacobian(model, data, fid, _LWA), data.M, data.nle, data.g, jdot_qdot

    def pack(self, q: np.ndarray, qd: np.ndarray, terms: PinocchioTerms, out: ModelState | None = None) -> ModelState:
        """The :class:`ModelState` of :meth:`terms` at (q, qd) (compiled backend): A(q)
        symmetrized, A^-1, J qdot, b = nle - g (eq. 3.22-3.26), written into ``out``'s arrays if
        given (each overwritten in place, so views of them stay valid)."""
        if out is None:
            n = self.nv
            shapes = (n, n, 3, (3, 3), 6, (6, n), 6, (n, n), (n, n), n, n)
            out = ModelState(*(np.empty(shape) for shape in shapes))
        pose, jac, mass_upper, nle, gravity, jdot_qdot = terms
        ok = pack_model_state(
            q, qd, pose, jac, mass_upper, nle, gravity, jdot_qdot, out.position, out.rotation, out.twist, out.jacobian,
            out.jdot_qdot, out.mass_matrix, out.mass_matrix_inv, out.coriolis, out.gravity, out.q, out.qd, self._inverse_scratch,
        )  # fmt: skip
        if not ok:
            raise InputError(f"A(q) is singular at q = {out.q}")
        return out

    def frame_pose(self, q: np.ndarray, frame: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation (3, 3) of a frame at q (thesis eq. 3.8)."""
        fid = self.frame_id if frame is None else self.frame_id_of(frame)
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        placement = self.data.oMf[fid]
        return placement.translation.copy(), placement.rotation.copy()

    def point_jacobian(self, q: np.ndarray, frame: str, offset: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and translational Jacobian (3, n) of a point on a frame.

        ``offset`` is the point in the frame's own coordinates. These are the Jacobians of the
        points subjected to the potential (PSPs, eq. 4.5). Call after :meth:`update` at the same q
        """
        fid = self.frame_id_of(frame)
        pin.computeJointJacobians(self.model, self.data, np.asarray(q, dtype=float))
        pin.updateFramePlacement(self.model, self.data, fid)
        placement = self.data.oMf[fid]
        jac = pin.getFrameJacobian(self.model, self.data, fid, _LWA)
        if offset is None:
            return placement.translation.copy(), jac[:3].copy()
        r_world = placement.rotation @ np.asarray(offset, dtype=float)
        # v_point = v_frame + omega x r  =>  J_point = J_v - [r]_x J_w
        jv = jac[:3] - pin.skew(r_world) @ jac[3:]
        return placement.translation + r_world, jv
