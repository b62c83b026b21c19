"""Stepping in chunks inside MuJoCo: the per-step work of a run as a compiled control callback.

A step of one of our mechanisms is MuJoCo's ``mj_step`` plus our own per-step work: the profile's
targets, the Dynamixel firmware's P law, the crease forces, and the read-outs of the stability guard,
the task and the settling. Called from Python between steps, that work costs the interpreter about
10 us a step beside a 35 us ``mj_step``. Here it runs inside MuJoCo instead: a numba ``cfunc``
installed once per process as ``mjcb_control``, so that ``mj_step(model, data, nstep=n)`` runs n
steps without coming back to Python. The Python bindings make that call, so MuJoCo's errors still
become exceptions, and they release the interpreter lock while it runs.

**The per-step loop's results, exactly.** MuJoCo calls ``mjcb_control`` inside step k after its
position and velocity stages. Every derived quantity (poses, contacts, constraint rows, energy,
flex edge lengths) is then the one the per-step loop reads after step k; only the state (qpos,
qvel, time) has not yet been integrated. So the callback at step k:

- first checks the state after step k - 1 (non-finite values, speeds), which it sees now;
- then does step k's own work, as ``Simulation.step`` does before ``mj_step``. The crease forces of
  the horn-carried vertices read MuJoCo's velocities (``cvel``, ``cdof``, ``subtree_com``) as the
  per-step loop finds them: from the previous step's forward pass. The callback keeps its own copy
  of them for that;
- last takes the read-outs after step k (strain, penetration, the task, the settling).

Events cut a chunk short. A run that is decided, a settling that ends on a fall, and a thrown
sphere that may be handed to the closed-form flight all stop the run after some step k inside a
chunk. The chunk then rewinds to its start (``mj_setState``, with the callback's own state) and
steps again to exactly k. A guard trip, or a MuJoCo warning anywhere in a chunk, rewinds it too.
The chunk is then stepped again through the per-step loop, which reports the divergence as it
always has. Goal writes and the motors' profile pieces change only between chunks: Python does
them there, and ends each chunk before the next is due.

``available()`` says whether this MuJoCo's ``mjData`` layout was recognized. It is read from
MuJoCo's own introspection and checked against a model at import. Where it was not recognized,
every run steps the per-step way. ``test_chunks`` compares the two bit for bit.
"""

from __future__ import annotations

import ctypes
import math
import threading
from functools import lru_cache
from typing import TYPE_CHECKING

import llvmlite.binding as llvm
import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic

from ..motors.dynamixel import _quadratic_into
from .kernels import crease_step, deepest_contact, interp_into, pwm_into, vertical_extent

if TYPE_CHECKING:  # pragma: no cover
    from .simulation import Simulation

# steps a chunk of an episode or a settling runs at most: a chunk costs about 10 us of Python on top
# of its steps, and one that has to rewind (an episode decided inside it) steps again up to this many
CHUNK_STEPS = 32
# ... of plain or live stepping, which rewinds only on a divergence: about 3 ms of the catapult,
# the most a live loop's chunk overruns its wall-clock budget (a 100 Hz publishing grid)
LONG_CHUNK_STEPS = 100
# simulations that may step at once in one process (threads), each in a slot of the registry
SLOTS = 32

# the registry the callback finds each simulation's context in: (mjData address, context address)
# per slot, 0 where free; its address reaches the compiled code as a linker symbol, so the compiled
# callback can be cached on disk and still finds this process's registry
_REGISTRY_SYMBOL = "origami_ros_chunk_registry"
_registry = np.zeros(2 * SLOTS, dtype=np.int64)
llvm.add_symbol(_REGISTRY_SYMBOL, _registry.ctypes.data)
_registry_lock = threading.Lock()
_free_slots = list(range(SLOTS))
_slot_count = threading.BoundedSemaphore(SLOTS)  # a thread past SLOTS at once waits for a slot


# --- raw memory, for the callback -----------------------------------------------------------------
@intrinsic
def _registry_address(typingctx):
    def codegen(context, builder, signature, args):
        module = builder.module
        symbol = module.globals.get(_REGISTRY_SYMBOL)
        if symbol is None:
            symbol = ir.GlobalVariable(module, ir.IntType(64), _REGISTRY_SYMBOL)
            symbol.linkage = "external"
        return builder.ptrtoint(symbol, ir.IntType(64))
    return types.int64(), codegen


def _pointer_intrinsic(element):
    @intrinsic
    def as_pointer(typingctx, address):
        signature = types.CPointer(element)(types.int64)

        def codegen(context, builder, sig, args):
            return builder.inttoptr(args[0], context.get_value_type(sig.return_type))
        return signature, codegen
    return as_pointer


_f64_at = _pointer_intrinsic(types.float64)
_i64_at = _pointer_intrinsic(types.int64)
_i32_at = _pointer_intrinsic(types.int32)


@intrinsic
def _address_of(typingctx, pointer):
    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], ir.IntType(64))
    return types.int64(pointer), codegen


# --- mjData's layout --------------------------------------------------------------------------------
_SCALAR_BYTES = {"int": 4, "unsigned int": 4, "float": 4, "mjtNum": 8, "double": 8, "mjtSize": 8,
                 "size_t": 8, "uintptr_t": 8, "mjtBool": 1, "mjtByte": 1, "char": 1}


@lru_cache(maxsize=None)
def _struct_layout(name: str) -> tuple[dict, int, int]:
    """({field: byte offset}, size, alignment) of MuJoCo struct ``name`` by the C layout rules, from
    MuJoCo's own introspection (``mujoco.introspect``)."""
    from mujoco.introspect import ast_nodes, structs

    offsets: dict[str, int] = {}
    offset, alignment = 0, 1
    for f in structs.STRUCTS[name].fields:
        kind, count = f.type, 1
        while isinstance(kind, ast_nodes.ArrayType):
            count *= int(np.prod(kind.extents))
            kind = kind.inner_type
        if isinstance(kind, ast_nodes.PointerType):
            size = align = 8
        elif kind.name in structs.STRUCTS:
            _, size, align = _struct_layout(kind.name)
        elif kind.name in _SCALAR_BYTES:
            size = align = _SCALAR_BYTES[kind.name]
        else:  # an enum
            size = align = 4
        offset = -(-offset // align) * align
        offsets[f.name] = offset
        offset += size * count
        alignment = max(alignment, align)
    return offsets, -(-offset // alignment) * alignment, alignment


# the mjData fields the callback reads through the struct: what changes address or value each step
_DATA_FIELDS = ("ncon", "nefc", "time", "contact", "efc_type", "efc_pos")
_CONTACT_FIELDS = ("dist", "geom1", "geom2", "geom", "flex")


@lru_cache(maxsize=1)
def _layout() -> tuple[int, ...] | None:
    """The byte offsets of ``_DATA_FIELDS`` in mjData, then mjContact's size and the offsets of
    ``_CONTACT_FIELDS`` in it; None unless every one checks out on a model with contacts."""
    try:
        data_at, _, _ = _struct_layout("mjData")
        contact_at, contact_size, _ = _struct_layout("mjContact")
        model = mujoco.MjModel.from_xml_string(
            '<mujoco><worldbody><geom name="floor" type="plane" size="1 1 .1"/>'
            '<body pos="0 0 .09"><freejoint/><geom type="box" size=".1 .1 .1"/></body>'
            '<body pos=".5 0 .095"><freejoint/><geom type="sphere" size=".1"/></body></worldbody></mujoco>')
        data = mujoco.MjData(model)
        data.time = 1234.5678
        mujoco.mj_forward(model, data)
        base = data._address
        if data.ncon < 2:
            return None
        checks = [
            (ctypes.c_int.from_address(base + data_at["ncon"]).value, data.ncon),
            (ctypes.c_int.from_address(base + data_at["nefc"]).value, data.nefc),
            (ctypes.c_double.from_address(base + data_at["time"]).value, data.time),
            (ctypes.c_int64.from_address(base + data_at["contact"]).value, data.contact.dist.ctypes.data),
            (ctypes.c_int64.from_address(base + data_at["efc_type"]).value, data.efc_type.ctypes.data),
            (ctypes.c_int64.from_address(base + data_at["efc_pos"]).value, data.efc_pos.ctypes.data),
            (ctypes.c_int64.from_address(base + data_at["qpos"]).value, data.qpos.ctypes.data),
            (data.contact.dist.strides[0], contact_size),
            (data.efc_type.dtype.itemsize, 4),
        ]
        first = data.contact.dist.ctypes.data
        for name in _CONTACT_FIELDS:
            checks.append((getattr(data.contact, name).ctypes.data - first, contact_at[name]))
        if any(seen != expected for seen, expected in checks):
            return None
        return tuple(data_at[n] for n in _DATA_FIELDS) + (contact_size,) + tuple(contact_at[n] for n in _CONTACT_FIELDS)
    except Exception:  # noqa: BLE001 - an unrecognized MuJoCo: step the per-step way
        return None


def available() -> bool:
    """Whether runs step in chunks here (this MuJoCo's mjData layout was recognized)."""
    return _layout() is not None


# --- the context the callback reads -------------------------------------------------------------------
# arrays, by index into the context: (address, length) each; the callback knows each one's dtype and
# columns
(A_QPOS, A_QVEL, A_CTRL, A_QFRC, A_XPOS, A_XIPOS, A_SUBTREE_COM, A_CVEL, A_CDOF, A_ENERGY, A_EDGES,
 A_GEOM_XPOS, A_FLEXVERT, A_PREV_SUBTREE_COM, A_PREV_CVEL, A_PREV_CDOF, A_STATE, A_LAST, A_BODY_IDS,
 A_VERTICES, A_WEIGHTS, A_DAMPERS, A_REST, A_TARGET, A_SLIDE_DOFS, A_GENERAL, A_CHAIN_DOF, A_ROOTS,
 A_DOF_PARENT, A_FORCES, A_DXL_ACT, A_DXL_GAIN, A_DXL_QPOS, A_GOAL, A_PIECE_START, A_C0, A_C1, A_C2,
 A_DESIRED, A_DIRECT_ACT, A_DIRECT_TIMES, A_DIRECT_VALUES, A_DIRECT_COUNTS, A_DIRECT_OUT, A_FOLD_TIMES,
 A_FOLD_VALUES, A_FOLD_COUNTS, A_FOLD_OUT, A_INVERSE_REST, A_SETTLE_GEOMS, A_SETTLE_TOPS, A_CONFIG,
 A_BALLS, A_REST_NOW, A_TOP_IDS, A_LEVER_IDS, A_LEVER_DIRECT, A_DIRECT_LO, A_DIRECT_HI, A_PREV_XPOS,
 A_PREV_XIPOS) = range(61)
N_ARRAYS = 61

# integers (the config array)
(C_MODE, C_HAS_CREASES, C_HAS_LINES, C_UNTARGETED, C_N_GENERAL, C_FOLLOW_PROFILE, C_FOLD_SCHEDULED,
 C_N_DIRECT, C_DIRECT_WIDTH, C_FOLD_WIDTH, C_HOLDING, C_N_MOTORS, C_TASK, C_BODY, C_GEOM, C_GROUND,
 C_UNTIL_DECIDED, C_FLIGHT, C_FLIGHT_QPOS, C_FLIGHT_EVERY, C_BASE_INDEX, C_GROUNDED_AT_START,
 C_HOLD_STEPS, C_OFF_NCON, C_OFF_NEFC, C_OFF_TIME, C_OFF_CONTACT, C_OFF_EFC_TYPE, C_OFF_EFC_POS,
 C_CONTACT_SIZE, C_CON_DIST, C_CON_GEOM1, C_CON_GEOM2, C_CON_GEOM, C_GUARD_EVERY, C_GUARD_LAST, C_CON_FLEX,
 C_CONTROLLER, C_BALL_BODY, C_BALL_ROOT, C_KEEP_PREVIOUS) = range(41)
N_CONFIG = 41

# floats (the state array, part of the block a chunk rewinds)
(S_STEP, S_DONE, S_EVENT, S_EVENT_AT, S_FOLD_TARGET, S_PROFILE_START, S_TIMESTEP, S_POWER, S_MAX_SPEED,
 S_MAX_KINETIC, S_STRAIN_LIMIT, S_MAX_STRAIN, S_MAX_PENETRATION, S_LAST_STRAIN, S_LAST_PENETRATION,
 S_MAX_HEIGHT, S_START_Z, S_LAUNCHED, S_LANDED, S_LANDED_X, S_LANDED_Y, S_LANDED_Z, S_THROWN, S_GIVE_UP,
 S_REACH_Z, S_LAUNCH_HEIGHT, S_MAX_EXTENT, S_QUIET, S_QUIET_ENERGY, S_TOUCHING, S_KP, S_KD, S_MAX_SLOPE,
 S_ON_TOP) = range(34)
N_STATE = 34

MODE_STEP, MODE_SETTLE, MODE_EPISODE = 0, 1, 2
TASK_NONE, TASK_OBJECT, TASK_THROW, TASK_FOLD, TASK_BALANCE = 0, 1, 2, 3, 4
# what stopped a chunk: nothing; a guard trip or warning (step it again the per-step way); the run
# decided, the settling fell or came to rest, a flight to look at, after step S_EVENT_AT
EVENT_NONE, EVENT_ABORT, EVENT_DECIDED, EVENT_FELL, EVENT_SETTLED, EVENT_FLIGHT = range(6)


@njit(cache=True, inline="always")
def _f64(ctx, index):
    return carray(_f64_at(ctx[2 * index]), (ctx[2 * index + 1],))


@njit(cache=True, inline="always")
def _f64_rows(ctx, index, columns):
    return carray(_f64_at(ctx[2 * index]), (ctx[2 * index + 1], columns))


@njit(cache=True, inline="always")
def _i64(ctx, index):
    return carray(_i64_at(ctx[2 * index]), (ctx[2 * index + 1],))


@njit(cache=True, inline="always")
def _i64_rows(ctx, index, columns):
    return carray(_i64_at(ctx[2 * index]), (ctx[2 * index + 1], columns))


@njit(cache=True, inline="always")
def _read_i32(address):
    return carray(_i32_at(address), (1,))[0]


@njit(cache=True, inline="always")
def _read_i64(address):
    return carray(_i64_at(address), (1,))[0]


@njit(cache=True, inline="always")
def _read_f64(address):
    return carray(_f64_at(address), (1,))[0]


@njit(cache=True, inline="always")
def _guarded(cfg, index):
    """Whether the guard looks at the state after step ``index`` of the run (counted from
    C_BASE_INDEX's origin): every C_GUARD_EVERY steps and after the run's last (C_GUARD_LAST)."""
    return (index + 1) % cfg[C_GUARD_EVERY] == 0 or index == cfg[C_GUARD_LAST]


@njit(cache=True)
def _stop(state, event, at):
    state[S_EVENT] = event
    state[S_EVENT_AT] = at
    state[S_DONE] = 1.0


@njit(cache=True)
def _pre_step(ctx, cfg, state, time):
    """Step k's own work, as ``Episode.step`` does it before ``mj_step``: the profile's targets, the
    balance controller, the motors' P law, the crease forces; False when the controller's targets
    are not finite."""
    ctrl = _f64(ctx, A_CTRL)
    if cfg[C_FOLLOW_PROFILE]:
        at = time - state[S_PROFILE_START]
        n = cfg[C_N_DIRECT]
        if n:
            out = _f64(ctx, A_DIRECT_OUT)
            width = cfg[C_DIRECT_WIDTH]
            interp_into(out, at, _f64_rows(ctx, A_DIRECT_TIMES, width), _f64_rows(ctx, A_DIRECT_VALUES, width),
                        _i64(ctx, A_DIRECT_COUNTS))
            act = _i64(ctx, A_DIRECT_ACT)
            for i in range(n):
                ctrl[act[i]] = out[i]
        if cfg[C_FOLD_SCHEDULED]:
            out = _f64(ctx, A_FOLD_OUT)
            width = cfg[C_FOLD_WIDTH]
            interp_into(out, at, _f64_rows(ctx, A_FOLD_TIMES, width), _f64_rows(ctx, A_FOLD_VALUES, width),
                        _i64(ctx, A_FOLD_COUNTS))
            state[S_FOLD_TARGET] = out[0]
    if cfg[C_CONTROLLER] and not _balance(ctx, cfg, state, ctrl):
        return False
    if cfg[C_N_MOTORS]:
        if cfg[C_HOLDING]:
            desired = _f64(ctx, A_GOAL)
        else:
            desired = _f64(ctx, A_DESIRED)
            _quadratic_into(desired, time, _f64(ctx, A_PIECE_START), _f64(ctx, A_C0), _f64(ctx, A_C1),
                            _f64(ctx, A_C2))
        pwm_into(ctrl, _i64(ctx, A_DXL_ACT), _f64(ctx, A_DXL_GAIN), desired, _f64(ctx, A_QPOS), _i64(ctx, A_DXL_QPOS))
    if cfg[C_HAS_CREASES]:
        _creases(ctx, cfg, state)
    if cfg[C_KEEP_PREVIOUS]:
        # the next step's controller and crease forces read this step's forward pass, as the
        # per-step loop does
        _f64_rows(ctx, A_PREV_SUBTREE_COM, 3)[:] = _f64_rows(ctx, A_SUBTREE_COM, 3)
        _f64_rows(ctx, A_PREV_CVEL, 6)[:] = _f64_rows(ctx, A_CVEL, 6)
        _f64_rows(ctx, A_PREV_CDOF, 6)[:] = _f64_rows(ctx, A_CDOF, 6)
        _f64_rows(ctx, A_PREV_XPOS, 3)[:] = _f64_rows(ctx, A_XPOS, 3)
        _f64_rows(ctx, A_PREV_XIPOS, 3)[:] = _f64_rows(ctx, A_XIPOS, 3)
    return True


@njit(cache=True)
def _balance(ctx, cfg, state, ctrl):
    """``controllers.BalanceController`` on the poses and velocities the per-step loop hands it (the
    previous step's forward pass), term for term; False when a target is not finite (the per-step
    loop's ``set_targets`` refuses it: the chunk steps again that way)."""
    xpos, xipos = _f64_rows(ctx, A_PREV_XPOS, 3), _f64_rows(ctx, A_PREV_XIPOS, 3)
    com, cvel = _f64_rows(ctx, A_PREV_SUBTREE_COM, 3), _f64_rows(ctx, A_PREV_CVEL, 6)
    top = _i64(ctx, A_TOP_IDS)
    c0, c1 = xpos[top[0], 0], xpos[top[0], 1]
    for i in range(1, top.shape[0]):  # numpy's mean over rows: a running sum, then the division
        c0 += xpos[top[i], 0]
        c1 += xpos[top[i], 1]
    c0, c1 = c0 / top.shape[0], c1 / top.shape[0]
    ball, root = cfg[C_BALL_BODY], cfg[C_BALL_ROOT]
    o0, o1 = xpos[ball, 0] - c0, xpos[ball, 1] - c1
    # mj_objectVelocity (world frame): cvel's linear part moved from the tree's centre of mass
    d0, d1, d2 = xipos[ball, 0] - com[root, 0], xipos[ball, 1] - com[root, 1], xipos[ball, 2] - com[root, 2]
    w0, w1, w2 = cvel[ball, 0], cvel[ball, 1], cvel[ball, 2]
    v0 = cvel[ball, 3] - (d1 * w2 - d2 * w1)
    v1 = cvel[ball, 4] - (d2 * w0 - d0 * w2)
    s0 = state[S_KP] * o0 + state[S_KD] * v0
    s1 = state[S_KP] * o1 + state[S_KD] * v1
    norm = math.sqrt(s0 * s0 + s1 * s1)
    if norm > state[S_MAX_SLOPE]:
        scale = state[S_MAX_SLOPE] / norm
        s0, s1 = s0 * scale, s1 * scale
    act, lo, hi = _i64(ctx, A_DIRECT_ACT), _f64(ctx, A_DIRECT_LO), _f64(ctx, A_DIRECT_HI)
    values = _f64(ctx, A_DIRECT_OUT)
    for j in range(act.shape[0]):
        values[j] = ctrl[act[j]]
    levers, slots = _i64(ctx, A_LEVER_IDS), _i64(ctx, A_LEVER_DIRECT)
    for i in range(levers.shape[0]):
        lever = levers[i]
        values[slots[i]] += (xpos[lever, 0] - c0) * s0 + (xpos[lever, 1] - c1) * s1
    for j in range(act.shape[0]):
        if not math.isfinite(values[j]):
            return False
        ctrl[act[j]] = min(max(values[j], lo[j]), hi[j])
    return True


@njit(cache=True)
def _creases(ctx, cfg, state):
    """The crease forces into qfrc_applied (``CreaseForces.apply``)."""
    qfrc, qvel = _f64(ctx, A_QFRC), _f64(ctx, A_QVEL)
    if not cfg[C_HAS_LINES]:
        qfrc[:] = 0.0
        return
    rest = _f64(ctx, A_REST)
    if not cfg[C_UNTARGETED]:
        # Creases.rest_angles: rest + f (target - rest) where a crease has a target
        target, now, f = _f64(ctx, A_TARGET), _f64(ctx, A_REST_NOW), state[S_FOLD_TARGET]
        for c in range(rest.shape[0]):
            now[c] = rest[c] if math.isnan(target[c]) else rest[c] + f * (target[c] - rest[c])
        rest = now
    prev_com = _f64_rows(ctx, A_PREV_SUBTREE_COM, 3)
    prev_cvel = _f64_rows(ctx, A_PREV_CVEL, 6)
    prev_cdof = _f64_rows(ctx, A_PREV_CDOF, 6)
    state[S_POWER] = crease_step(
        _f64_rows(ctx, A_XPOS, 3), _i64(ctx, A_BODY_IDS), qvel, _i64_rows(ctx, A_VERTICES, 4),
        _f64(ctx, A_WEIGHTS), _f64(ctx, A_DAMPERS), rest, _f64(ctx, A_LAST), _i64_rows(ctx, A_SLIDE_DOFS, 3),
        _i64(ctx, A_GENERAL), _i64(ctx, A_CHAIN_DOF), _i64(ctx, A_ROOTS), prev_com, _f64_rows(ctx, A_XIPOS, 3),
        prev_cvel, prev_cdof, _i64(ctx, A_DOF_PARENT), qfrc, _f64_rows(ctx, A_FORCES, 3))


@njit(cache=True)
def _touching_ground(data, cfg, geom, ground, closer_than):
    """Whether a contact of this step closer than ``closer_than`` (m) pairs ``geom`` with the ground
    (``ObjectTask.touching``'s ground test with TOUCHING_M)."""
    n = _read_i32(data + cfg[C_OFF_NCON])
    if n == 0:
        return False
    base, size = _read_i64(data + cfg[C_OFF_CONTACT]), cfg[C_CONTACT_SIZE]
    for i in range(n):
        row = base + i * size
        g1, g2 = _read_i32(row + cfg[C_CON_GEOM1]), _read_i32(row + cfg[C_CON_GEOM2])
        if ((g1 == geom and g2 == ground) or (g2 == geom and g1 == ground)) \
                and _read_f64(row + cfg[C_CON_DIST]) < closer_than:
            return True
    return False


@njit(cache=True)
def _on_sheet_only(data, cfg, geom, ground, closer_than):
    """``BalanceTask``'s test: a contact of this step closer than ``closer_than`` (m) pairs ``geom``
    with the sheet (a flex), and none pairs it with the ground."""
    n = _read_i32(data + cfg[C_OFF_NCON])
    base, size = _read_i64(data + cfg[C_OFF_CONTACT]), cfg[C_CONTACT_SIZE]
    sheet = False
    for i in range(n):
        row = base + i * size
        g1, g2 = _read_i32(row + cfg[C_CON_GEOM1]), _read_i32(row + cfg[C_CON_GEOM2])
        if (g1 != geom and g2 != geom) or not _read_f64(row + cfg[C_CON_DIST]) < closer_than:
            continue
        if g1 == ground or g2 == ground:
            return False
        if _read_i32(row + cfg[C_CON_FLEX]) >= 0 or _read_i32(row + cfg[C_CON_FLEX] + 4) >= 0:
            sheet = True
    return sheet


@njit(cache=True)
def _objects_on_ground(data, cfg, geoms, ground):
    """``Simulation._objects_on_ground``: how many of ``geoms`` a contact of this step pairs with the
    ground (contact.geom, at any distance)."""
    n = _read_i32(data + cfg[C_OFF_NCON])
    if n == 0:
        return 0
    base, size, at = _read_i64(data + cfg[C_OFF_CONTACT]), cfg[C_CONTACT_SIZE], cfg[C_CON_GEOM]
    count = 0
    for g in geoms:
        for i in range(n):
            row = base + i * size
            a, b = _read_i32(row + at), _read_i32(row + at + 4)
            if (a == ground and b == g) or (b == ground and a == g):
                count += 1
                break
    return count


@njit(cache=True)
def _after_episode_step(ctx, cfg, state, data, k, time):
    """The read-outs the per-step loop takes after step k, from this step's derived quantities:
    the guard's energy and strain tests, the strain and penetration maxima, the task."""
    if not _guarded(cfg, cfg[C_BASE_INDEX] + k):
        return
    energy, edges, inverse = _f64(ctx, A_ENERGY), _f64(ctx, A_EDGES), _f64(ctx, A_INVERSE_REST)
    if energy[1] > state[S_MAX_KINETIC]:
        _stop(state, EVENT_ABORT, k)
        return
    strain = 0.0
    for e in range(edges.shape[0]):
        strain = max(strain, abs(edges[e] * inverse[e] - 1.0))
    if strain > state[S_STRAIN_LIMIT]:
        _stop(state, EVENT_ABORT, k)
        return
    depth = 0.0
    if _read_i32(data + cfg[C_OFF_NCON]):
        rows = _read_i32(data + cfg[C_OFF_NEFC])
        depth = deepest_contact(carray(_i32_at(_read_i64(data + cfg[C_OFF_EFC_TYPE])), (rows,)),
                                carray(_f64_at(_read_i64(data + cfg[C_OFF_EFC_POS])), (rows,)))
    state[S_LAST_STRAIN], state[S_LAST_PENETRATION] = strain, depth
    if strain > state[S_MAX_STRAIN]:
        state[S_MAX_STRAIN] = strain
    if depth > state[S_MAX_PENETRATION]:
        state[S_MAX_PENETRATION] = depth
    task = cfg[C_TASK]
    if task == TASK_OBJECT or task == TASK_THROW:
        xpos = _f64_rows(ctx, A_XPOS, 3)
        body = cfg[C_BODY]
        z = xpos[body, 2]
        if z > state[S_MAX_HEIGHT]:
            state[S_MAX_HEIGHT] = z
        if task == TASK_THROW:
            if state[S_LAUNCHED] == 0.0 and state[S_MAX_HEIGHT] - state[S_START_Z] > state[S_LAUNCH_HEIGHT]:
                state[S_LAUNCHED] = 1.0
            if state[S_LANDED] == 0.0 and _f64_rows(ctx, A_GEOM_XPOS, 3)[cfg[C_GEOM], 2] < state[S_REACH_Z] \
                    and _touching_ground(data, cfg, cfg[C_GEOM], cfg[C_GROUND], state[S_TOUCHING]):
                state[S_LANDED] = 1.0
                state[S_LANDED_X], state[S_LANDED_Y], state[S_LANDED_Z] = xpos[body, 0], xpos[body, 1], xpos[body, 2]
                state[S_THROWN] = state[S_LAUNCHED]
            if cfg[C_UNTIL_DECIDED] and (state[S_LANDED] != 0.0 or (
                    state[S_LAUNCHED] == 0.0 and time + state[S_TIMESTEP] > state[S_GIVE_UP])):
                _stop(state, EVENT_DECIDED, k)
    elif task == TASK_BALANCE:
        xpos = _f64_rows(ctx, A_XPOS, 3)
        z = xpos[cfg[C_BODY], 2]
        if z > state[S_MAX_HEIGHT]:
            state[S_MAX_HEIGHT] = z
        if _on_sheet_only(data, cfg, cfg[C_GEOM], cfg[C_GROUND], state[S_TOUCHING]):
            state[S_ON_TOP] += state[S_TIMESTEP]
    elif task == TASK_FOLD:
        extent = vertical_extent(_f64_rows(ctx, A_FLEXVERT, 3))
        if extent > state[S_MAX_EXTENT]:
            state[S_MAX_EXTENT] = extent


@njit(cache=True)
def _after_settle_step(ctx, cfg, state, data, k):
    """The settling loop's read-outs after step k: the quiet count, and a fall to the ground."""
    energy = _f64(ctx, A_ENERGY)
    state[S_QUIET] = state[S_QUIET] + 1.0 if energy[1] < state[S_QUIET_ENERGY] else 0.0
    geoms, tops = _i64(ctx, A_SETTLE_GEOMS), _f64(ctx, A_SETTLE_TOPS)
    centres = _f64_rows(ctx, A_GEOM_XPOS, 3)
    low = False
    for i in range(geoms.shape[0]):
        if centres[geoms[i], 2] < tops[i]:
            low = True
    if low and _objects_on_ground(data, cfg, geoms, cfg[C_GROUND]) > cfg[C_GROUNDED_AT_START]:
        state[S_QUIET] = 0.0
        _stop(state, EVENT_FELL, k)
    elif state[S_QUIET] >= cfg[C_HOLD_STEPS]:
        _stop(state, EVENT_SETTLED, k)


@njit(cache=True)
def state_ok(qpos: np.ndarray, qvel: np.ndarray, max_speed: float) -> bool:
    """The guard's non-finite and speed tests of a state: qpos (nq,), qvel (nv,), max_speed m/s."""
    for value in qpos:
        if not np.isfinite(value):
            return False
    for value in qvel:
        if not np.isfinite(value) or abs(value) > max_speed:
            return False
    return True


@njit(cache=True)
def _state_checks(ctx, cfg, state, k):
    """The guard's tests of the state after step k - 1 (non-finite, too fast) and, for a flight the
    closed form may take, whether the check after step k - 1 must run in Python; False to stop."""
    qpos = _f64(ctx, A_QPOS)
    if _guarded(cfg, cfg[C_BASE_INDEX] + k - 1) and not state_ok(qpos, _f64(ctx, A_QVEL), state[S_MAX_SPEED]):
        _stop(state, EVENT_ABORT, k - 1)
        return False
    if cfg[C_FLIGHT] and (cfg[C_BASE_INDEX] + k - 1) % cfg[C_FLIGHT_EVERY] == 0 \
            and state[S_LAUNCHED] != 0.0 and state[S_LANDED] == 0.0:
        # FlightShortcut.try_hand_over refuses a start inside a reach ball; elsewhere Python looks
        a = cfg[C_FLIGHT_QPOS]
        x0, x1, x2 = qpos[a], qpos[a + 1], qpos[a + 2]
        balls = _f64_rows(ctx, A_BALLS, 4)
        inside = False
        for b in range(balls.shape[0]):
            if (x0 - balls[b, 0]) ** 2 + (x1 - balls[b, 1]) ** 2 + (x2 - balls[b, 2]) ** 2 <= balls[b, 3] * balls[b, 3]:
                inside = True
                break
        if not inside:
            _stop(state, EVENT_FLIGHT, k - 1)
            return False
    return True


@njit(cache=True)
def _on_control(data: int) -> None:
    registry = carray(_i64_at(_registry_address()), (2 * SLOTS,))
    address = 0
    for s in range(SLOTS):
        if registry[2 * s] == data:
            address = registry[2 * s + 1]
            break
    if address == 0:
        return
    ctx = carray(_i64_at(address), (2 * N_ARRAYS,))
    state = _f64(ctx, A_STATE)
    if state[S_DONE] != 0.0:
        return
    cfg = _i64(ctx, A_CONFIG)
    k = int(state[S_STEP])
    state[S_STEP] = k + 1
    mode = cfg[C_MODE]
    if mode == MODE_EPISODE and k > 0 and not _state_checks(ctx, cfg, state, k):
        return
    time = _read_f64(data + cfg[C_OFF_TIME])
    if not _pre_step(ctx, cfg, state, time):
        _stop(state, EVENT_ABORT, k)
        return
    if mode == MODE_EPISODE:
        _after_episode_step(ctx, cfg, state, data, k, time)
    elif mode == MODE_SETTLE:
        _after_settle_step(ctx, cfg, state, data, k)


@cfunc(types.void(types.voidptr, types.voidptr), cache=True)
def _control_callback(model, data):
    _on_control(_address_of(data))


_installed = False


def _install() -> None:
    """Install the callback as mjcb_control (once per process; it does nothing for an mjData that
    is not stepping in a chunk)."""
    global _installed
    if not _installed:
        mujoco.set_mjcb_control(_control_callback.ctypes)
        _installed = True


def _check_installed() -> None:
    """RuntimeError when other code replaced mjcb_control (one per process): the chunk would step
    without our per-step work. Such a process steps the per-step way (``Simulation.chunked = False``)."""
    if mujoco.get_mjcb_control() is not _control_callback.ctypes:
        raise RuntimeError("mujoco's mjcb_control is no longer origami_ros's chunk callback (other code set "
                           "it): set Simulation.chunked = False to step such simulations the per-step way")


def controller_ball_body(controller) -> str:
    """The MuJoCo body of a BalanceController's sphere."""
    from ..model import names

    return names.object_body(controller.ball)


def _steps_within(gap_s: float, step_s: float, most: int) -> int:
    """How many steps (at most ``most``) a chunk may take so that something ``gap_s`` s ahead of its
    first step stays ahead of all its later ones, a whole step to spare for round-off in the
    accumulated time (at least 1: the first step's own due work Python has done)."""
    if not math.isfinite(gap_s):
        return most
    return max(1, min(most, int(gap_s / step_s)))


class ChunkStepper:
    """Steps one Simulation in chunks inside MuJoCo (see the module's docstring). Build it with
    ``Simulation.chunk_stepper()``; it holds the context the callback reads, refreshed per chunk
    where Python may have replaced an array."""

    def __init__(self, sim: "Simulation"):
        layout = _layout()
        if layout is None:
            raise RuntimeError("stepping in chunks is not available with this MuJoCo")
        _install()
        self.sim = sim
        m, d = sim.model, sim.data
        self._m, self._d = m, d
        creases = sim.creases
        lines = 0 if creases is None else len(creases.table.line)
        nb, nv = m.nbody, m.nv
        sizes = (N_STATE, lines, 3 * nb, 6 * nb, 6 * nv, 3 * nb, 3 * nb)
        self.block = np.zeros(sum(sizes))
        edges = np.cumsum((0,) + sizes)
        self.state = self.block[edges[0]:edges[1]]
        self.last = self.block[edges[1]:edges[2]]
        self.prev_com = self.block[edges[2]:edges[3]].reshape(nb, 3)
        self.prev_cvel = self.block[edges[3]:edges[4]].reshape(nb, 6)
        self.prev_cdof = self.block[edges[4]:edges[5]].reshape(nv, 6)
        self.prev_xpos = self.block[edges[5]:edges[6]].reshape(nb, 3)
        self.prev_xipos = self.block[edges[6]:edges[7]].reshape(nb, 3)
        self._snapshot_block = np.zeros_like(self.block)
        self._integration = mujoco.mjtState.mjSTATE_INTEGRATION
        self._snapshot = np.empty(mujoco.mj_stateSize(m, self._integration))
        self._warning_number = np.asarray(d.warning.number)
        self._warning_info = np.asarray(d.warning.lastinfo)
        self._snapshot_number = self._warning_number.copy()
        self._snapshot_info = self._warning_info.copy()
        self.config = np.zeros(N_CONFIG, dtype=np.int64)
        self.ctx = np.zeros(2 * N_ARRAYS, dtype=np.int64)
        self._ctx_address = self.ctx.ctypes.data
        self._held: dict[int, np.ndarray] = {}
        # RK4 runs four forward passes a step, each of which would call the callback
        self._rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        self._has_motors = len(sim._dxl) > 0
        cfg = self.config
        (cfg[C_OFF_NCON], cfg[C_OFF_NEFC], cfg[C_OFF_TIME], cfg[C_OFF_CONTACT], cfg[C_OFF_EFC_TYPE],
         cfg[C_OFF_EFC_POS], cfg[C_CONTACT_SIZE], cfg[C_CON_DIST], cfg[C_CON_GEOM1], cfg[C_CON_GEOM2],
         cfg[C_CON_GEOM], cfg[C_CON_FLEX]) = layout
        for index, array in ((A_QPOS, d.qpos), (A_QVEL, d.qvel), (A_CTRL, d.ctrl), (A_QFRC, d.qfrc_applied),
                             (A_XPOS, d.xpos), (A_XIPOS, d.xipos), (A_SUBTREE_COM, d.subtree_com),
                             (A_CVEL, d.cvel), (A_CDOF, d.cdof), (A_ENERGY, d.energy),
                             (A_EDGES, d.flexedge_length), (A_GEOM_XPOS, d.geom_xpos),
                             (A_FLEXVERT, np.asarray(d.flexvert_xpos).reshape(-1, 3)),
                             (A_PREV_SUBTREE_COM, self.prev_com), (A_PREV_CVEL, self.prev_cvel),
                             (A_PREV_CDOF, self.prev_cdof), (A_PREV_XPOS, self.prev_xpos),
                             (A_PREV_XIPOS, self.prev_xipos), (A_STATE, self.state), (A_LAST, self.last),
                             (A_CONFIG, cfg), (A_DXL_ACT, sim._dxl_act), (A_DXL_GAIN, sim._dxl_gain),
                             (A_DXL_QPOS, sim._dxl_qpos), (A_DESIRED, np.zeros(len(sim._dxl))),
                             (A_DIRECT_ACT, sim._direct_act), (A_DIRECT_OUT, np.zeros(len(sim._direct))),
                             (A_INVERSE_REST, sim._inverse_rest), (A_FOLD_OUT, np.zeros(1))):
            self._put(index, array)
        times, values, counts = sim.track._table(sim._direct_names)
        self._put(A_DIRECT_TIMES, times)
        self._put(A_DIRECT_VALUES, values)
        self._put(A_DIRECT_COUNTS, counts)
        cfg[C_N_DIRECT], cfg[C_DIRECT_WIDTH] = len(sim._direct), times.shape[1] if times.ndim == 2 else 0
        cfg[C_N_MOTORS] = len(sim._dxl)
        cfg[C_FOLD_SCHEDULED] = int(sim._fold_scheduled)
        if sim._fold_scheduled:
            from ..pattern.types import FOLD_CONTROL
            times, values, counts = sim.track._table((FOLD_CONTROL,))
            self._put(A_FOLD_TIMES, times)
            self._put(A_FOLD_VALUES, values)
            self._put(A_FOLD_COUNTS, counts)
            cfg[C_FOLD_WIDTH] = times.shape[1]
        cfg[C_HAS_CREASES] = int(creases is not None)
        cfg[C_HAS_LINES] = int(lines > 0)
        if creases is not None:
            cfg[C_UNTARGETED] = int(creases._untargeted and creases.stages is None)
            cfg[C_N_GENERAL] = len(creases._general)
            self._put(A_REST_NOW, np.zeros(lines))
            for index, array in ((A_BODY_IDS, creases.body_ids), (A_VERTICES, creases.table.vertices),
                                 (A_SLIDE_DOFS, creases._slide_dofs), (A_GENERAL, creases._general),
                                 (A_CHAIN_DOF, creases._general_chain), (A_ROOTS, creases._general_root),
                                 (A_DOF_PARENT, creases._dof_parent), (A_FORCES, creases._forces),
                                 (A_TARGET, creases.table.target)):
                self._put(index, array)
        from .simulation import TOUCHING_M  # (simulation imports this module)
        self.state[S_TOUCHING] = TOUCHING_M
        cfg[C_KEEP_PREVIOUS] = int(cfg[C_N_GENERAL] > 0)
        self._profiles = None
        self._crease_arrays = None
        self._watched: tuple[tuple[int, float, int], ...] = ()

    # --- the context ---------------------------------------------------------------------------
    def _put(self, index: int, array: np.ndarray) -> None:
        """Point context entry ``index`` at ``array`` (kept alive here), its rows as length."""
        if not array.flags.c_contiguous:
            raise ValueError(f"chunk context entry {index}: the array is not contiguous")
        self._held[index] = array
        self.ctx[2 * index] = array.ctypes.data
        self.ctx[2 * index + 1] = array.shape[0] if array.ndim else 1

    def supported(self) -> bool:
        """Whether this simulation's per-step work is all the callback knows: not a staged fold, and
        not RK4 (the integrator is read when the stepper is made)."""
        creases = self.sim.creases
        return not self._rk4 and (creases is None or creases.stages is None)

    def _refresh(self) -> None:
        """Re-point what Python may have replaced since the last chunk (the motors' profiles after a
        reset, the crease springs), and the motors' holding flag; advance the profiles to now."""
        sim = self.sim
        profiles = sim.motor_profiles
        if profiles is not self._profiles:
            self._profiles = profiles
            for index, array in ((A_GOAL, profiles.goal), (A_PIECE_START, profiles._start), (A_C0, profiles._c0),
                                 (A_C1, profiles._c1), (A_C2, profiles._c2)):
                self._put(index, array)
        if self._has_motors:
            profiles.positions(float(self._d.time))  # crossing into the next piece, as the step would
        # the model's timestep may have been changed since the last chunk (the give-up time and the
        # balance task's clock add it up as MuJoCo does)
        self.state[S_TIMESTEP] = self._m.opt.timestep
        self.config[C_HOLDING] = int(profiles._holding)
        creases = sim.creases
        if creases is not None:
            arrays = (creases.weights, creases.dampers, creases.rest)
            if self._crease_arrays is None or any(a is not b for a, b in zip(arrays, self._crease_arrays)):
                self._crease_arrays = arrays
                self._put(A_WEIGHTS, creases.weights)
                self._put(A_DAMPERS, creases.dampers)
                self._put(A_REST, creases.rest)

    def _chunk_limit(self, follow_profile: bool, most: int | None = None) -> int:
        """Steps (at most ``most``, default CHUNK_STEPS) the next chunk may take before Python's next
        due work: a goal write (with ``follow_profile``) or a motor profile's next piece."""
        most = CHUNK_STEPS if most is None else most
        sim, step_s, now = self.sim, float(self._m.opt.timestep), float(self._d.time)
        limit = _steps_within(sim.motor_profiles._next_change - now, step_s, most) if self._has_motors else most
        writes = sim._goal_writes
        if follow_profile and sim._next_write < len(writes):
            # apply_profile writes once writes[...][0] <= time - profile_start + 1e-9
            gap = writes[sim._next_write][0] - 1e-9 - (now - sim.profile_start_s)
            limit = min(limit, _steps_within(gap, step_s, most))
        return limit

    def _sync_in(self, follow_profile: bool) -> None:
        sim, state = self.sim, self.state
        state[S_FOLD_TARGET] = sim.fold_target
        state[S_PROFILE_START] = sim.profile_start_s
        self.config[C_FOLLOW_PROFILE] = int(follow_profile)
        creases = sim.creases
        if creases is not None and len(self.last):
            self.last[:] = creases._last

    def _sync_out(self) -> None:
        sim, state = self.sim, self.state
        sim.fold_target = float(state[S_FOLD_TARGET])
        creases = sim.creases
        if creases is not None and len(self.last):
            creases._last = self.last.copy()
            creases.last_damping_power = float(state[S_POWER])

    # --- chunks --------------------------------------------------------------------------------
    def _watch(self, geoms, tops, low_too: bool) -> None:
        """Watch these object geoms (ids) for reaching the ground: below ``tops`` (their
        ``Simulation.ground_reach_z``, m) they may touch it, which stops the run inside a chunk.
        low_too: watch one that is that low already (a throw decided at its first touch), else
        leave it out (a settling counts only objects that come down)."""
        m, d = self._m, self._d
        watched = []
        for geom, top in zip(geoms, tops):
            if not low_too and d.geom_xpos[geom, 2] <= top:
                continue
            body = int(m.geom_bodyid[geom])
            joint = int(m.body_jntadr[body])
            if m.body_jntnum[body] == 1 and m.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE:
                watched.append((int(geom), float(top), int(m.jnt_dofadr[joint]) + 2))
        self._watched = tuple(watched)

    def _ground_limit(self, most: int) -> int:
        """Steps (at most ``most``) before a watched object could reach the ground, falling under
        gravity alone from its present height and speed: a chunk that ends about there rewinds few
        steps when the object does touch (a cost only: events are found exactly however far off)."""
        d, step_s = self._d, float(self._m.opt.timestep)
        g = max(-float(self._m.opt.gravity[2]), 0.0)
        limit = most
        for geom, top, vz in self._watched:
            drop = float(d.geom_xpos[geom, 2]) - top
            if drop <= 0.0:
                return 1
            speed = max(-float(d.qvel[vz]), 0.0)
            fall_s = drop / speed if g == 0.0 else (math.sqrt(speed * speed + 2.0 * g * drop) - speed) / g
            if math.isfinite(fall_s):
                limit = min(limit, int(fall_s / step_s) + 1)
        return max(1, limit)

    def _begin(self) -> None:
        """Take what a rewind returns to: the state, the callback's own state, the warnings."""
        d = self._d
        self._take_previous()
        mujoco.mj_getState(self._m, d, self._snapshot, self._integration)
        self._snapshot_block[:] = self.block
        self._snapshot_number[:] = self._warning_number
        self._snapshot_info[:] = self._warning_info

    def _take_previous(self) -> None:
        """The forward pass a chunk's first step reads as the previous one: MuJoCo's now."""
        if self.config[C_KEEP_PREVIOUS]:
            d = self._d
            self.prev_com[:] = d.subtree_com
            self.prev_cvel[:] = d.cvel
            self.prev_cdof[:] = d.cdof
            self.prev_xpos[:] = d.xpos
            self.prev_xipos[:] = d.xipos

    def _rewind(self) -> None:
        """Back to the chunk's start, the MuJoCo velocities the per-step loop reads first included."""
        d = self._d
        mujoco.mj_setState(self._m, d, self._snapshot, self._integration)
        self.block[:] = self._snapshot_block
        self._warning_number[:] = self._snapshot_number
        self._warning_info[:] = self._snapshot_info
        if self.config[C_KEEP_PREVIOUS]:
            d.subtree_com[:] = self.prev_com
            d.cvel[:] = self.prev_cvel
            d.cdof[:] = self.prev_cdof
            d.xpos[:] = self.prev_xpos
            d.xipos[:] = self.prev_xipos

    def _run(self, n: int) -> int:
        """Step ``n`` steps with the callback on; the event that stopped the callback (EVENT_*)."""
        state = self.state
        state[S_STEP] = state[S_DONE] = state[S_EVENT] = 0.0
        _check_installed()
        d_address = self._d._address
        _slot_count.acquire()
        with _registry_lock:
            slot = _free_slots.pop()
        _registry[2 * slot + 1] = self._ctx_address
        _registry[2 * slot] = d_address
        try:
            mujoco.mj_step(self._m, self._d, nstep=n)
        finally:
            _registry[2 * slot] = 0
            with _registry_lock:
                _free_slots.append(slot)
            _slot_count.release()
        return int(state[S_EVENT])

    def _warned(self, guard) -> bool:
        """Whether MuJoCo raised a warning since ``guard`` (a StabilityGuard) started: it trips on one."""
        return bool((self._warning_number > guard._warned).any())

    def guarded_steps(self, n: int, follow_profile: bool, guard, every: int, deadline: float | None,
                      clock) -> tuple[int, object]:
        """``LiveSimulation._advance``'s loop in chunks: ``n`` steps with ``guard`` (a StabilityGuard)
        looking after every ``every`` steps and after the last, stopping at such a look once
        ``clock()`` passes ``deadline``; (steps taken, the Divergence or None). A trip anywhere in a
        chunk steps it again the per-step way, which finds and reports it as ever."""
        sim, cfg, state, limits = self.sim, self.config, self.state, guard.limits
        cfg[C_MODE], cfg[C_TASK], cfg[C_UNTIL_DECIDED], cfg[C_FLIGHT] = MODE_EPISODE, TASK_NONE, 0, 0
        self._use_controller(None)
        cfg[C_GUARD_EVERY], cfg[C_GUARD_LAST] = every, n - 1
        state[S_MAX_SPEED], state[S_MAX_KINETIC], state[S_STRAIN_LIMIT] = (
            limits.max_speed, limits.max_kinetic_energy, limits.max_strain)
        state[S_LAST_STRAIN], state[S_LAST_PENETRATION] = guard.last_strain, guard.last_penetration
        self._sync_in(follow_profile)
        done = 0
        while done < n:
            if follow_profile:
                sim._apply_goal_writes()
            self._refresh()
            k = min(n - done, self._chunk_limit(follow_profile, LONG_CHUNK_STEPS))
            if done + k < n and k > every:
                k -= (done + k) % every  # end on a look, where the deadline is looked at
            cfg[C_BASE_INDEX] = done
            self._begin()
            event = self._run(k)
            looked = (done + k) % every == 0 or done + k == n
            if event == EVENT_NONE and (self._warned(guard) or (
                    looked and not state_ok(self._d.qpos, self._d.qvel, limits.max_speed))):
                event = EVENT_ABORT
            if event == EVENT_ABORT:
                self._rewind()
                self._sync_out()
                guard.last_strain, guard.last_penetration = float(state[S_LAST_STRAIN]), float(state[S_LAST_PENETRATION])
                end = done + k
                while done < end:
                    block = min(every - done % every, end - done)
                    sim._step_each(block, follow_profile)
                    done += block
                    if done % every == 0 or done == n:
                        divergence = guard.check(int(round(sim.time / float(self._m.opt.timestep))))
                        if divergence is not None:
                            return done, divergence
                self._sync_in(follow_profile)
                continue
            done += k
            if looked:
                guard.last_strain, guard.last_penetration = float(state[S_LAST_STRAIN]), float(state[S_LAST_PENETRATION])
                if deadline is not None and clock() >= deadline:
                    break
        self._sync_out()
        return done, None

    # --- what runs in chunks -------------------------------------------------------------------
    def step(self, n: int, follow_profile: bool) -> None:
        """``Simulation.step(n, follow_profile=...)``, in chunks."""
        sim = self.sim
        self.config[C_MODE] = MODE_STEP
        self._use_controller(None)
        self._sync_in(follow_profile)
        left = n
        while left > 0:
            if follow_profile:
                sim._apply_goal_writes()
            self._refresh()
            k = min(left, self._chunk_limit(follow_profile, LONG_CHUNK_STEPS))
            self._take_previous()
            self._run(k)
            left -= k
        self._sync_out()

    def settle(self, max_steps: int, hold_steps: int, quiet_energy_j: float, objects: np.ndarray, tops: np.ndarray,
               ground: int, grounded_at_start: int) -> tuple[int, int, bool]:
        """The settling loop of ``Simulation.settle`` in chunks: (steps, quiet steps at the end, fell)."""
        cfg, state = self.config, self.state
        cfg[C_MODE] = MODE_SETTLE
        self._use_controller(None)
        cfg[C_HOLD_STEPS], cfg[C_GROUND], cfg[C_GROUNDED_AT_START] = hold_steps, ground, grounded_at_start
        self._put(A_SETTLE_GEOMS, np.ascontiguousarray(objects, dtype=np.int64))
        self._put(A_SETTLE_TOPS, np.ascontiguousarray(tops, dtype=float))
        self._watch(objects, tops, False)
        state[S_QUIET_ENERGY] = quiet_energy_j
        state[S_QUIET] = 0.0
        self._sync_in(False)
        steps, fell = 0, False
        while steps < max_steps and state[S_QUIET] < hold_steps:
            self._refresh()
            k = min(max_steps - steps, hold_steps - int(state[S_QUIET]), self._chunk_limit(False),
                    self._ground_limit(CHUNK_STEPS))
            self._begin()
            if self._run(k) == EVENT_FELL:
                at = int(state[S_EVENT_AT])
                self._rewind()
                self._run(at + 1)
                steps += at + 1
                fell = True
                break
            steps += k
        self._sync_out()
        return steps, int(state[S_QUIET]), fell

    def balance_supported(self) -> bool:
        """Whether the callback can run a ``controllers.BalanceController`` here: its levers are
        direct controls (no Dynamixel motor, whose goal writes stay in Python)."""
        sim = self.sim
        return not len(sim._dxl) and len(sim.pattern.actuators) <= len(sim._direct)

    def _use_controller(self, controller) -> None:
        """Configure the callback's balance law from ``controller`` (None: no controller)."""
        cfg, state, sim = self.config, self.state, self.sim
        cfg[C_CONTROLLER] = int(controller is not None)
        cfg[C_KEEP_PREVIOUS] = int(cfg[C_N_GENERAL] > 0 or controller is not None)
        if controller is None:
            return
        top_ids, lever_ids = controller._body_ids(sim)
        m = self._m
        ball = m.body(controller_ball_body(controller)).id
        cfg[C_BALL_BODY], cfg[C_BALL_ROOT] = ball, int(m.body_rootid[ball])
        state[S_KP], state[S_KD], state[S_MAX_SLOPE] = controller.gains.kp, controller.gains.kd, controller.gains.max_slope
        self._put(A_TOP_IDS, np.ascontiguousarray(top_ids, dtype=np.int64))
        self._put(A_LEVER_IDS, np.ascontiguousarray(lever_ids, dtype=np.int64))
        # lever i moves control i (the actuators come first), at its place among the direct ones
        slot = {int(c): j for j, c in enumerate(sim._direct)}
        self._put(A_LEVER_DIRECT, np.array([slot[i] for i in range(len(lever_ids))], dtype=np.int64))
        self._put(A_DIRECT_LO, np.array([sim.controls[i].ctrl_range[0] for i in sim._direct], dtype=float))
        self._put(A_DIRECT_HI, np.array([sim.controls[i].ctrl_range[1] for i in sim._direct], dtype=float))

    def episode(self, episode, steps: int, until_decided: bool, task_code: int, launch_height_m: float,
                flight_every: int) -> None:
        """``run_episode``'s loop over ``episode`` (a ``runner.Episode``) in chunks, up to ``steps``
        steps in all; ``task_code`` (TASK_*) says which read-outs its task takes. The episode's
        controller, if any, is a BalanceController ``balance_supported`` accepts."""
        sim, task, guard, cfg, state = self.sim, episode.task, episode.guard, self.config, self.state
        self._use_controller(episode.controller)
        cfg[C_MODE], cfg[C_TASK], cfg[C_UNTIL_DECIDED] = MODE_EPISODE, task_code, int(until_decided)
        cfg[C_GUARD_EVERY], cfg[C_GUARD_LAST] = 1, -1
        limits = guard.limits
        state[S_MAX_SPEED], state[S_MAX_KINETIC], state[S_STRAIN_LIMIT] = (
            limits.max_speed, limits.max_kinetic_energy, limits.max_strain)
        shortcut = episode._shortcut
        cfg[C_FLIGHT] = int(shortcut is not None)
        if shortcut is not None:
            cfg[C_FLIGHT_QPOS], cfg[C_FLIGHT_EVERY] = shortcut._qpos, flight_every
            self._put(A_BALLS, np.ascontiguousarray(shortcut._balls, dtype=float).reshape(-1, 4))
        if task_code in (TASK_OBJECT, TASK_THROW, TASK_BALANCE):
            cfg[C_BODY], cfg[C_GEOM], cfg[C_GROUND] = task._body, task._geom, task._ground
            state[S_START_Z], state[S_LAUNCH_HEIGHT] = task.start[2], launch_height_m
        self._watch((), (), False)
        if task_code == TASK_THROW:
            state[S_GIVE_UP], state[S_REACH_Z] = task._give_up_s, task._ground_reach_z
            if until_decided:
                self._watch((task._geom,), (task._ground_reach_z,), True)
        follow = episode.follow_profile
        self._sync_in(follow)
        self._episode_in(episode, task_code)
        decided = task.decided
        while episode.steps < steps:
            if follow:
                sim._apply_goal_writes()
            self._refresh()
            k = min(steps - episode.steps, self._chunk_limit(follow), self._ground_limit(CHUNK_STEPS))
            cfg[C_BASE_INDEX] = episode.steps
            self._begin()
            event = self._run(k)
            if event == EVENT_NONE and (self._warned(guard) or not state_ok(self._d.qpos, self._d.qvel,
                                                                              limits.max_speed)):
                event = EVENT_ABORT
            if event == EVENT_ABORT:
                # a guard trip somewhere in the chunk: the per-step loop takes it again and reports it
                self._rewind()
                self._sync_out()
                self._episode_out(episode, task_code)
                for _ in range(k):
                    if not episode.step() or (until_decided and (decided() or episode.finished)):
                        return
                self._sync_in(follow)
                self._episode_in(episode, task_code)
                continue
            if event in (EVENT_DECIDED, EVENT_FLIGHT):
                k = int(state[S_EVENT_AT]) + 1
                self._rewind()
                self._run(k)
            episode.steps += k
            if event == EVENT_DECIDED:
                break
            if shortcut is not None and (episode.steps - 1) % flight_every == 0:
                # the flight check after the chunk's last step (or the one it stopped for), in Python
                self._episode_out(episode, task_code)
                episode._hand_over_flight()
                if episode.finished:  # the task has taken the flight's read-outs
                    self._sync_out()
                    return
        self._sync_out()
        self._episode_out(episode, task_code)

    def _episode_in(self, episode, task_code: int) -> None:
        state, task, guard = self.state, episode.task, episode.guard
        state[S_MAX_STRAIN], state[S_MAX_PENETRATION] = episode.max_strain, episode.max_penetration
        state[S_LAST_STRAIN], state[S_LAST_PENETRATION] = guard.last_strain, guard.last_penetration
        if task_code in (TASK_OBJECT, TASK_THROW, TASK_BALANCE):
            state[S_MAX_HEIGHT] = task.max_height
        if task_code == TASK_BALANCE:
            state[S_ON_TOP] = task.on_top_time
        if task_code == TASK_THROW:
            state[S_LAUNCHED], state[S_THROWN] = float(task.launched), float(task.thrown)
            state[S_LANDED] = float(task.first_ground is not None)
            if task.first_ground is not None:
                state[S_LANDED_X], state[S_LANDED_Y], state[S_LANDED_Z] = task.first_ground
        if task_code == TASK_FOLD:
            state[S_MAX_EXTENT] = task.max_extent

    def _episode_out(self, episode, task_code: int) -> None:
        state, task, guard = self.state, episode.task, episode.guard
        episode.max_strain, episode.max_penetration = float(state[S_MAX_STRAIN]), float(state[S_MAX_PENETRATION])
        guard.last_strain, guard.last_penetration = float(state[S_LAST_STRAIN]), float(state[S_LAST_PENETRATION])
        if task_code in (TASK_OBJECT, TASK_THROW, TASK_BALANCE):
            task.max_height = float(state[S_MAX_HEIGHT])
        if task_code == TASK_BALANCE:
            task.on_top_time = float(state[S_ON_TOP])
        if task_code == TASK_THROW:
            task.launched, task.thrown = bool(state[S_LAUNCHED]), bool(state[S_THROWN])
            if state[S_LANDED] and task.first_ground is None:
                task.first_ground = np.array(state[S_LANDED_X:S_LANDED_Z + 1])
        if task_code == TASK_FOLD:
            task.max_extent = float(state[S_MAX_EXTENT])
