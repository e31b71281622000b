"""The env's physics loop as one compiled call per policy step.

:func:`run_physics_steps` runs the ``frame_skip`` physics steps of one policy step without
returning to Python: at each one the analytic model (:func:`js10_env.chain.chain_terms`), the
null-space torque of the obstacle's potential (eq. 4.5-4.7), the null-space joint-limit potential, the
posture target of the null-space actions (:func:`posture_null_torque`), the env's control step
(:func:`js10_env.control.kernels.physics_step`: F/T reading, eq. 4.18-4.19, the OSC, the
records), ``mj_step`` itself and the pad's contacts and friction
(:func:`js10_env.control.kernels.surface_contact_friction`). It is the same arithmetic, in the
same order, as the env's step-by-step path, so that episodes are identical to the bit (tested).

The loop calls MuJoCo's C functions (``mj_step``, ``mj_objectVelocity``) through their
addresses in ``libmujoco`` and reads the few ``mjData`` fields that are not numpy arrays in
the bindings (``ncon``, ``nl``, the ``contact`` and ``efc_force`` arrays, which move every
step) at offsets computed from MuJoCo's own struct description (``mujoco.introspect``). The
layout is checked against the bindings' views on a test model with contacts and a joint at its
limit (:func:`mujoco_layout`); where anything does not match, or numba is missing, the env
runs its step-by-step path instead.

The loop stops early and hands the step back to Python (code :data:`NEEDS_PYTHON`) on anything
unusual after an ``mj_step``: a possible instability (a joint speed near 50 rad/s, or any of
MuJoCo's warning counters changed since the policy step began: bad controls, qpos, qvel or
qacc, a full contact or constraint arena, a singular inertia), a contact besides the pad's, a
joint at its limit, a force over the safety limit, more contacts than its buffers hold. Python
then classifies that step with the same code as the step-by-step path, and resumes the loop. A
torque of the controller that is not finite stops it before that step's ``mj_step``
(:data:`NONFINITE_TORQUE`): MuJoCo would zero such controls, or the clipping would make an
infinite torque the actuator limit, and the step would go on from a torque nobody commanded.

MuJoCo's warnings reach the bindings' handler as on the Python path (tested: the instability
test prints MuJoCo's warning from inside the loop). A
fatal MuJoCo error inside ``mj_step`` (``mju_error``, which the bindings turn into a Python
exception by throwing a C++ exception) is not guaranteed to unwind through compiled frames;
none of the tasks comes near such a condition, and ``physics_loop="per_step"`` keeps it a
catchable exception.
"""

from __future__ import annotations

import ctypes
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from js10_env import _numba_cache  # noqa: F401  (numba's cache dir, keyed by the kernel sources: before any kernel is defined)
from js10_env.chain import chain_scratch_size, chain_terms
from js10_env.control.kernels import (
    HAVE_NUMBA,
    _jit,
    _jit_inline,
    joint_limit_null_torque,
    obstacle_psp_torque,
    pack_workspace_state,
    physics_step,
    surface_contact_friction,
)

DONE = 0
"""All requested physics steps ran."""
LAMBDA_SINGULAR = 1
"""Lambda^-1 was singular (plain inverse) at the returned step, before its ``mj_step``."""
MASS_SINGULAR = 2
"""A(q) was singular at the returned step, before its ``mj_step``."""
NEEDS_PYTHON = 3
"""The returned step's ``mj_step`` ran; Python classifies it (and finishes its contacts if
``surface contacts pending`` is set in the loop's state)."""
NONFINITE_TORQUE = 4
"""The controller's torque (before the actuator limits) at the returned step is not finite;
that step's ``mj_step`` did not run (an unstable simulation)."""

# rows of the loop's int64 configuration (``LoopConfig.ints``)
(
    I_STEP_FN, I_OBJVEL_FN, I_MODEL, I_DATA, I_OFF_NCON, I_OFF_NL, I_OFF_CONTACT, I_OFF_EFC_FORCE,
    I_CONTACT_SIZE, I_C_GEOM, I_C_DIM, I_C_EFC_ADDRESS, I_C_POS, I_C_FRAME, I_FRICTION, I_SURFACE_GEOM,
    I_PAD_GEOM, I_PYRAMIDAL, I_PAD_BODY, I_OBJ_BODY, I_AVOID, I_PENDING, I_TOOL_INERTIA,
) = range(23)  # fmt: skip
N_INTS = 23
"""Length of the loop's int64 configuration."""
# rows of its float64 configuration
F_MU, F_SLIP, F_FORCE_LIMIT, F_OBSTACLE_RADIUS, F_OBSTACLE_GAIN, F_OBSTACLE_INFLUENCE, F_JL_GAIN, F_JL_MARGIN = range(8)


@dataclass(frozen=True)
class MujocoLayout:
    """Byte offsets in ``mjData`` and ``mjContact`` of what the compiled loop reads."""

    ncon: int
    nl: int
    contact: int
    efc_force: int
    contact_size: int
    contact_geom: int
    contact_dim: int
    contact_efc_address: int
    contact_pos: int
    contact_frame: int
    mj_step: int
    """Address of ``mj_step`` in libmujoco."""
    mj_object_velocity: int
    """Address of ``mj_objectVelocity``."""


_PRIMITIVES = {
    "mjtNum": ctypes.c_double, "float": ctypes.c_float, "int": ctypes.c_int, "unsigned int": ctypes.c_uint,
    "mjtSize": ctypes.c_int64, "size_t": ctypes.c_size_t, "uintptr_t": ctypes.c_size_t, "mjtBool": ctypes.c_ubyte,
    "mjtByte": ctypes.c_ubyte, "char": ctypes.c_char, "uint64_t": ctypes.c_uint64, "int64_t": ctypes.c_int64,
    "uint32_t": ctypes.c_uint32, "int32_t": ctypes.c_int32, "uint8_t": ctypes.c_uint8, "int8_t": ctypes.c_int8,
}  # fmt: skip


def _ctypes_struct(name: str, structs: dict[str, Any], ast: Any, made: dict[str, Any]) -> Any:
    """A ctypes mirror of MuJoCo struct ``name`` from its introspected field list."""
    if name in made:
        return made[name]

    def ctype(t: Any) -> Any:
        if isinstance(t, ast.PointerType):
            return ctypes.c_void_p
        if isinstance(t, ast.ArrayType):
            inner = ctype(t.inner_type)
            for extent in reversed(t.extents):
                inner = inner * extent
            return inner
        if isinstance(t, ast.ValueType):
            if t.name in _PRIMITIVES:
                return _PRIMITIVES[t.name]
            if t.name in structs:
                return _ctypes_struct(t.name, structs, ast, made)
        raise TypeError(f"no ctypes mirror for {t!r}")

    cls = type(name, (ctypes.Structure,), {"_fields_": [(f.name, ctype(f.type)) for f in structs[name].fields]})
    made[name] = cls
    return cls


_CHECK_XML = """<mujoco><worldbody><geom name="floor" type="plane" size="1 1 0.1"/>
<body pos="0 0 0.1"><freejoint/><geom type="sphere" size="0.1"/></body>
<body pos="0.5 0 0.5"><joint name="hinge" type="hinge" axis="0 1 0" limited="true" range="-0.1 0.1"/>
<geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" contype="0" conaffinity="0"/></body>
</worldbody></mujoco>"""


@functools.cache
def mujoco_layout() -> MujocoLayout | None:
    """The offsets the compiled loop needs, checked against the bindings' views on a test model
    (contacts, constraint forces, a joint at its limit); None if anything does not match."""
    try:
        from mujoco.introspect import ast_nodes, structs

        made: dict[str, Any] = {}
        data_t = _ctypes_struct("mjData", structs.STRUCTS, ast_nodes, made)
        contact_t = _ctypes_struct("mjContact", structs.STRUCTS, ast_nodes, made)
        library = ctypes.CDLL(str(next(Path(mujoco.__file__).parent.glob("libmujoco.so*"))))
        layout = MujocoLayout(
            ncon=data_t.ncon.offset, nl=data_t.nl.offset, contact=data_t.contact.offset, efc_force=data_t.efc_force.offset,
            contact_size=ctypes.sizeof(contact_t), contact_geom=contact_t.geom.offset, contact_dim=contact_t.dim.offset,
            contact_efc_address=contact_t.efc_address.offset, contact_pos=contact_t.pos.offset, contact_frame=contact_t.frame.offset,
            mj_step=int(ctypes.cast(library.mj_step, ctypes.c_void_p).value or 0),
            mj_object_velocity=int(ctypes.cast(library.mj_objectVelocity, ctypes.c_void_p).value or 0),
        )  # fmt: skip
        model = mujoco.MjModel.from_xml_string(_CHECK_XML)
        data = mujoco.MjData(model)
        data.qpos[7] = 0.2  # the hinge beyond its limit
        for _ in range(20):
            mujoco.mj_step(model, data)
        raw = data_t.from_address(data._address)
        contact = data.contact
        checks = (
            data.ncon >= 1 and data.nl == 1 and raw.ncon == data.ncon and raw.nl == data.nl and raw.nefc == data.nefc,
            raw.qpos == data.qpos.ctypes.data and raw.qvel == data.qvel.ctypes.data,
            raw.contact == contact.dist.ctypes.data and raw.efc_force == data.efc_force.ctypes.data,
            contact.geom.strides[0] == layout.contact_size,
            contact.geom.ctypes.data - raw.contact == layout.contact_geom,
            contact.dim.ctypes.data - raw.contact == layout.contact_dim,
            contact.efc_address.ctypes.data - raw.contact == layout.contact_efc_address,
            contact.pos.ctypes.data - raw.contact == layout.contact_pos,
            contact.frame.ctypes.data - raw.contact == layout.contact_frame,
            layout.mj_step != 0 and layout.mj_object_velocity != 0,
            all(off % 8 == 0 for off in (layout.contact, layout.efc_force, layout.contact_size, layout.contact_pos, layout.contact_frame)),
            all(off % 4 == 0 for off in (layout.ncon, layout.nl, layout.contact_geom, layout.contact_dim, layout.contact_efc_address)),
        )
        return layout if all(checks) else None
    except Exception:  # noqa: BLE001 - any mismatch means: run the step-by-step path
        return None


@_jit
def torques_finite(torque: np.ndarray) -> bool:
    """Whether every entry of ``torque`` is finite (the check of both physics paths)."""
    for j in range(torque.shape[0]):  # noqa: SIM110 - a loop numba compiles
        if not math.isfinite(torque[j]):
            return False
    return True


if HAVE_NUMBA:
    from llvmlite import ir
    from numba import carray, types
    from numba.extending import intrinsic

    def _address_as_pointer(dtype: Any) -> Any:
        """An intrinsic that turns an int64 address into a pointer to ``dtype`` (for ``carray``)."""

        @intrinsic
        def cast(typingctx: Any, address: Any) -> Any:
            sig = types.CPointer(dtype)(types.int64)

            def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
                return builder.inttoptr(args[0], context.get_value_type(types.CPointer(dtype)))

            return sig, codegen

        return cast

    _f64_ptr = _address_as_pointer(types.float64)
    _i32_ptr = _address_as_pointer(types.int32)
    _i64_ptr = _address_as_pointer(types.int64)

    @intrinsic
    def _mj_step(typingctx: Any, function: Any, model: Any, data: Any) -> Any:
        """``mj_step(m, d)`` through its address (an argument, so that the kernel caches)."""
        sig = types.void(types.int64, types.int64, types.int64)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            ptr = ir.IntType(8).as_pointer()
            fnty = ir.FunctionType(ir.VoidType(), [ptr, ptr])
            fn = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(fn, [builder.inttoptr(args[1], ptr), builder.inttoptr(args[2], ptr)])
            return context.get_dummy_value()

        return sig, codegen

    @intrinsic
    def _mj_object_velocity(typingctx: Any, function: Any, model: Any, data: Any, objtype: Any, objid: Any, result: Any, local: Any) -> Any:
        """``mj_objectVelocity(m, d, objtype, objid, res, flg_local)`` through its address."""
        sig = types.void(types.int64, types.int64, types.int64, types.int64, types.int64, types.int64, types.int64)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            ptr, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
            fnty = ir.FunctionType(ir.VoidType(), [ptr, ptr, i32, i32, ptr, i32])
            fn = builder.inttoptr(args[0], fnty.as_pointer())
            m, d, res = (builder.inttoptr(args[k], ptr) for k in (1, 2, 5))
            builder.call(fn, [m, d, builder.trunc(args[3], i32), builder.trunc(args[4], i32), res, builder.trunc(args[6], i32)])
            return context.get_dummy_value()

        return sig, codegen

    @_jit
    def _surface_contacts(
        ints: np.ndarray,
        floats: np.ndarray,
        velocity: np.ndarray,
        com: np.ndarray,
        xfrc: np.ndarray,
        summary: np.ndarray,
        index_out: np.ndarray,
        force_out: np.ndarray,
    ) -> bool:
        """Plant._update_surface_contacts after an ``mj_step``, on the raw ``mjData``; False
        (nothing done) if there are more contacts than ``index_out`` holds."""
        data = ints[I_DATA]
        fields = carray(_i32_ptr(data), (ints[I_OFF_NL] // 4 + 1,))
        ncon = fields[ints[I_OFF_NCON] // 4]
        if ncon == 0:
            if summary[2] != 0.0:
                for j in range(6):
                    xfrc[j] = 0.0
                summary[2] = 0.0
            summary[0] = 0.0
            summary[1] = 0.0
            return True
        if ncon > index_out.shape[0]:
            return False
        _mj_object_velocity(ints[I_OBJVEL_FN], ints[I_MODEL], data, ints[I_OBJ_BODY], ints[I_PAD_BODY], velocity.ctypes.data, 0)
        pointers = carray(_i64_ptr(data), (ints[I_OFF_EFC_FORCE] // 8 + 1,))
        contact, size = pointers[ints[I_OFF_CONTACT] // 8], ints[I_CONTACT_SIZE]
        as_int = carray(_i32_ptr(contact), (ncon * size // 4,))
        as_float = carray(_f64_ptr(contact), (ncon * size // 8,))
        geom = np.empty((ncon, 2), dtype=np.int32)
        efc_address = np.empty(ncon, dtype=np.int32)
        dim = np.empty(ncon, dtype=np.int32)
        points = np.empty((ncon, 3))
        frames = np.empty((ncon, 9))
        nefc = 0
        for c in range(ncon):
            base_i, base_f = c * size // 4, c * size // 8
            geom[c, 0] = as_int[base_i + ints[I_C_GEOM] // 4]
            geom[c, 1] = as_int[base_i + ints[I_C_GEOM] // 4 + 1]
            efc_address[c] = as_int[base_i + ints[I_C_EFC_ADDRESS] // 4]
            dim[c] = as_int[base_i + ints[I_C_DIM] // 4]
            for a in range(3):
                points[c, a] = as_float[base_f + ints[I_C_POS] // 8 + a]
            for a in range(9):
                frames[c, a] = as_float[base_f + ints[I_C_FRAME] // 8 + a]
            rows = dim[c] if dim[c] == 1 or ints[I_PYRAMIDAL] == 0 else 2 * (dim[c] - 1)
            nefc = max(nefc, efc_address[c] + rows)
        efc_force = carray(_f64_ptr(pointers[ints[I_OFF_EFC_FORCE] // 8]), (max(nefc, 1),))
        surface_contact_friction(
            geom, efc_address, dim, efc_force, ints[I_PYRAMIDAL] != 0, ints[I_SURFACE_GEOM], ints[I_PAD_GEOM], points, frames,
            velocity, com, floats[F_MU], floats[F_SLIP], xfrc, summary, index_out, force_out,
        )  # fmt: skip
        return True

    @_jit_inline
    def _null_space_torque(
        w: Any, ints: np.ndarray, floats: np.ndarray, zero_null: np.ndarray, psp_joints: np.ndarray, psp_segment_joint: np.ndarray,
        psp_segment_placements: np.ndarray, psp_starts: np.ndarray, psp_ends: np.ndarray, psp_radii: np.ndarray,
        obstacle_center: np.ndarray, q_lower: np.ndarray, q_upper: np.ndarray, posture_target: np.ndarray, posture_gain: float,
    ) -> np.ndarray:  # fmt: skip
        """The null-space torque Gamma_0's additions at the packed state ``w`` (the workspace
        record): eq. 4.5-4.7's obstacle potential (when ``ints[I_AVOID]``), the joint-limit
        potential (gain ``floats[F_JL_GAIN]``) and the posture target, summed in that order;
        ``zero_null`` when none is on.

        The record's fields go to the kernels as plain arrays (``w.q[:]``; numba types a field itself as a nested
        array): the types of the env's Python calls of the same kernels, so that numba compiles each of them once."""
        avoid = ints[I_AVOID] != 0
        jl_gain = floats[F_JL_GAIN]
        null_torque = zero_null
        if avoid:
            # with_torque a runtime bool (avoid, True here), as in ObstaclePotential.near's calls: a literal True
            # would be another type, and another compiled variant
            null_torque = obstacle_psp_torque(
                w.q[:], w.qd[:], psp_joints, psp_segment_joint, psp_segment_placements, psp_starts, psp_ends, psp_radii,
                obstacle_center, floats[F_OBSTACLE_RADIUS], floats[F_OBSTACLE_GAIN], floats[F_OBSTACLE_INFLUENCE], 1e-3,
                w.mass_matrix_inv[:], avoid, w.jacobian[:], ints[I_TOOL_INERTIA] != 0,
            )[0]  # fmt: skip
        if jl_gain != 0.0:
            jl = joint_limit_null_torque(w.q[:], w.mass_matrix[:], q_lower, q_upper, jl_gain, floats[F_JL_MARGIN])
            null_torque = jl if not avoid else null_torque + jl
        if posture_gain != 0.0:  # the posture target of the null-space actions
            posture = posture_null_torque(w.q[:], w.mass_matrix[:], posture_target, posture_gain)
            null_torque = posture if not (avoid or jl_gain != 0.0) else null_torque + posture
        return null_torque

    @_jit_inline
    def _needs_python(
        qvel: np.ndarray, ncon: int, nl: int, normal_force: float, force_limit: float, warnings: np.ndarray,
        warnings_at_start: np.ndarray, contacts_allowed: float,
    ) -> bool:  # fmt: skip
        """Whether the step just taken must go to Python's checks (``PhysicsLoop._classify``): a
        joint speed near Python's limit, an active joint-limit constraint (``nl``, ``mjData.nl``), a
        normal force past ``force_limit``, a new MuJoCo warning, or more contacts than the pad's."""
        qv = 0.0  # Python decides at 2500 (rad/s)^2, with numpy's sum: stop a little before
        for j in range(qvel.shape[0]):
            qv += qvel[j] * qvel[j]
        if not (qv < 2499.0) or nl != 0 or normal_force > force_limit:
            return True
        for k in range(warnings.shape[0]):  # any MuJoCo warning during the policy step
            if warnings[k] != warnings_at_start[k]:
                return True
        return ncon > contacts_allowed

    @_jit
    def run_physics_steps(
        ints: np.ndarray,
        floats: np.ndarray,
        start: int,
        stop: int,
        ws: np.ndarray,
        terms: np.ndarray,
        placements: np.ndarray,
        masses: np.ndarray,
        coms: np.ndarray,
        inertias: np.ndarray,
        armature: np.ndarray,
        gravity: np.ndarray,
        frame_joint: int,
        frame_placement: np.ndarray,
        qpos: np.ndarray,
        qvel: np.ndarray,
        ctrl: np.ndarray,
        sensordata: np.ndarray,
        warnings: np.ndarray,
        warnings_at_start: np.ndarray,
        ft_xmat: np.ndarray,
        kp: np.ndarray,
        kv: np.ndarray,
        omega: np.ndarray,
        omega_bar: np.ndarray,
        wrench_desired: np.ndarray,
        force_integral: np.ndarray,
        flags: np.ndarray,
        params: np.ndarray,
        target_positions: np.ndarray,
        target_velocities: np.ndarray,
        target_accelerations: np.ndarray,
        ft_noise: np.ndarray,
        zero_null: np.ndarray,
        psp_joints: np.ndarray,
        psp_segment_joint: np.ndarray,
        psp_segment_placements: np.ndarray,
        psp_starts: np.ndarray,
        psp_ends: np.ndarray,
        psp_radii: np.ndarray,
        obstacle_center: np.ndarray,
        q_lower: np.ndarray,
        q_upper: np.ndarray,
        posture_target: np.ndarray,
        posture_gain: float,
        velocity: np.ndarray,
        com: np.ndarray,
        xfrc: np.ndarray,
        summary: np.ndarray,
        index_out: np.ndarray,
        force_out: np.ndarray,
        normal: np.ndarray,
    ) -> tuple[int, int]:
        """Physics steps ``start`` to ``stop`` (rows of the reference and noise arrays and of
        the workspace's records). Returns (step, code): (stop, DONE), or the step at which it
        stopped with :data:`LAMBDA_SINGULAR`, :data:`MASS_SINGULAR`, :data:`NONFINITE_TORQUE`
        or :data:`NEEDS_PYTHON`. ``terms`` is a (6,)-field record of scratch arrays for the
        model's terms; ``warnings`` is MuJoCo's warning counters (``mjData.warning.number``),
        ``warnings_at_start`` their copy at the start of the policy step."""
        t = terms[0]  # its fields as plain arrays ([:]): the types of the Python calls of chain_terms and physics_step
        pose, jac, mass, nle, grav, jdq, chain_scratch = t.pose[:], t.jac[:], t.mass[:], t.nle[:], t.grav[:], t.jdq[:], t.chain_scratch[:]
        w = ws[0]
        model, data = ints[I_MODEL], ints[I_DATA]
        fields = carray(_i32_ptr(data), (ints[I_OFF_NL] // 4 + 1,))
        off_ncon, off_nl = ints[I_OFF_NCON] // 4, ints[I_OFF_NL] // 4
        friction, avoid = ints[I_FRICTION] != 0, ints[I_AVOID] != 0
        null_from_state = avoid or floats[F_JL_GAIN] != 0.0 or posture_gain != 0.0
        force_limit = floats[F_FORCE_LIMIT]
        ints[I_PENDING] = 0
        for i in range(start, stop):
            chain_terms(
                qpos, qvel, placements, masses, coms, inertias, armature, gravity, frame_joint, frame_placement, pose, jac, mass, nle, grav,
                jdq, chain_scratch,
            )  # fmt: skip
            null_torque = zero_null
            if null_from_state:  # the null-space torques computed from the packed state
                if not pack_workspace_state(ws, qpos, qvel, pose, jac, mass, nle, grav, jdq):
                    return i, MASS_SINGULAR
                null_torque = _null_space_torque(
                    w, ints, floats, zero_null, psp_joints, psp_segment_joint, psp_segment_placements, psp_starts, psp_ends, psp_radii,
                    obstacle_center, q_lower, q_upper, posture_target, posture_gain,
                )  # fmt: skip
            status = physics_step(
                ws, pose, jac, mass, nle, grav, jdq, qpos, qvel, ctrl, sensordata, ft_xmat, kp, kv, omega, omega_bar,
                wrench_desired, force_integral, flags, params, target_positions, target_velocities, target_accelerations,
                ft_noise, null_torque, i, not null_from_state,
            )  # fmt: skip
            if status != 0:
                return i, status
            if not torques_finite(w.torque[:]):
                return i, NONFINITE_TORQUE
            _mj_step(ints[I_STEP_FN], model, data)
            if friction:
                if not _surface_contacts(ints, floats, velocity, com, xfrc, summary, index_out, force_out):
                    ints[I_PENDING] = 1
                    return i, NEEDS_PYTHON
                normal[i] = summary[1]
            if _needs_python(qvel, fields[off_ncon], fields[off_nl], normal[i], force_limit, warnings, warnings_at_start, summary[0] if friction else 0.0):
                return i, NEEDS_PYTHON
        return stop, DONE

else:  # pragma: no cover - without numba the env runs its step-by-step path
    run_physics_steps = None


def terms_record(n: int) -> np.ndarray:
    """Scratch arrays for the model's terms inside :func:`run_physics_steps` (one record): the
    terms, and ``chain_scratch``, the working arrays of :func:`~js10_env.chain.chain_terms`."""
    f8 = np.float64
    dtype = np.dtype(
        [
            ("pose", f8, (4, 4)), ("jac", f8, (6, n)), ("mass", f8, (n, n)), ("nle", f8, (n,)), ("grav", f8, (n,)), ("jdq", f8, (6,)),
            ("chain_scratch", f8, (chain_scratch_size(n),)),
        ]
    )  # fmt: skip
    return np.zeros(1, dtype=dtype)


@_jit
def posture_null_torque(q: np.ndarray, mass: np.ndarray, target: np.ndarray, gain: float) -> np.ndarray:
    """Gamma_p = A(q) k (q_pref - q): the posture target of the null-space actions
    (:mod:`js10_env.actions`) as a joint torque, which the OSC projects through N^T (eq. 3.42)
    and damps by its null-space dissipation; the same function on both physics paths."""
    n = q.shape[0]
    out = np.empty(n)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += mass[i, j] * (gain * (target[j] - q[j]))
        out[i] = acc
    return out
