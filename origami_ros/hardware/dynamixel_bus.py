"""``MotorBus`` over ``dynamixel_sdk`` (Protocol 2.0): the only module that imports the SDK.

Every call checks the communication result and the status packet's error byte and raises
``BusError`` saying what failed, on which motor and port. A status error byte with only the alert
bit (0x80) set is not a failure: the instruction was carried out and the motor reports a latched
hardware error, which the node reads from Hardware Error Status. Group sync reads are trusted only
where ``isAvailable`` says so (``getData`` returns 0 silently for missing data). Exceptions from
the serial layer (a vanished port) become ``BusError(port_lost=True)``.

Not thread-safe (neither is the SDK): one thread owns a ``DynamixelBus``.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence, TypeVar

import dynamixel_sdk as sdk

from .bus import (
    ADDR_GOAL_POSITION, ADDR_HARDWARE_ERROR_STATUS, ADDR_MOVING, ADDR_OPERATING_MODE, ADDR_PRESENT_POSITION,
    ADDR_PRESENT_VELOCITY, ADDR_PROFILE_ACCELERATION, ADDR_TORQUE_ENABLE, BusError, MotorBus, MotorState,
    to_signed32,
)

T = TypeVar("T")
_STATE_START, _STATE_LENGTH = ADDR_PRESENT_VELOCITY, 8          # Present Velocity 128 + Present Position 132
_ERROR_NUMBER_MASK = 0x7F                                       # bit 7 is the hardware-error alert


class _PortHandler(sdk.PortHandler):
    """The SDK's port with ``margin_ms`` added to every reply timeout (the SDK allows
    2 x 16 ms + 2 ms + the bytes' time; an emulator on a loaded machine may need longer)."""

    def __init__(self, port_name: str, margin_ms: float):
        super().__init__(port_name)
        self.margin_ms = margin_ms

    def setPacketTimeout(self, packet_length):  # noqa: N802 - the SDK's name
        super().setPacketTimeout(packet_length)
        self.packet_timeout += self.margin_ms


class DynamixelBus(MotorBus):
    """A Protocol 2.0 bus on ``port`` (a serial device or a pty path) at ``baud_rate`` bit/s;
    ``reply_margin_ms`` lengthens the SDK's reply timeouts (0 for real motors)."""

    def __init__(self, port: str, baud_rate: int = 57600, reply_margin_ms: float = 0.0):
        self.port_name = port
        self.baud_rate = baud_rate
        self.reply_margin_ms = reply_margin_ms
        self._port: sdk.PortHandler | None = None
        self._packet = sdk.PacketHandler(2.0)
        self.alerts: set[int] = set()          # ids whose last status packet carried the alert bit

    # -- plumbing -------------------------------------------------------------------------------
    def open(self) -> None:
        port = _PortHandler(self.port_name, self.reply_margin_ms)
        try:
            opened = port.openPort() and port.setBaudRate(self.baud_rate)
        except Exception as exc:                                # serial.SerialException, OSError
            raise BusError(f"cannot open the port: {exc}", port=self.port_name) from exc
        if not opened:
            raise BusError(f"cannot open the port at {self.baud_rate} bit/s (unsupported baud rate?)",
                           port=self.port_name)
        self._port = port

    def close(self) -> None:
        if self._port is not None:
            try:
                self._port.closePort()
            except Exception:
                pass
            self._port = None

    @property
    def is_open(self) -> bool:
        return self._port is not None

    def _require_port(self) -> sdk.PortHandler:
        if self._port is None:
            raise BusError("the port is not open", port=self.port_name, port_lost=True)
        return self._port

    def _guarded(self, what: str, motor_id: int | None, call: Callable[[], T]) -> T:
        """Run an SDK call; a serial-layer exception means the port is gone."""
        port = self._require_port()
        try:
            return call()
        except BusError:
            raise
        except Exception as exc:
            port.is_using = False                              # the SDK leaves the port "busy" otherwise
            raise BusError(f"{what}: the port failed ({type(exc).__name__}: {exc})", motor_id,
                           self.port_name, port_lost=True) from exc

    def _check(self, what: str, motor_id: int | None, result: int, error: int = 0) -> None:
        if result != sdk.COMM_SUCCESS:
            raise BusError(f"{what}: {self._packet.getTxRxResult(result)}", motor_id, self.port_name)
        if error & sdk.ERRBIT_ALERT and motor_id is not None:
            self.alerts.add(motor_id)
        elif motor_id is not None:
            self.alerts.discard(motor_id)
        if error & _ERROR_NUMBER_MASK:
            raise BusError(f"{what}: refused, {self._packet.getRxPacketError(error & _ERROR_NUMBER_MASK)}",
                           motor_id, self.port_name, refused=True)

    def _write(self, what: str, motor_id: int, address: int, size: int, value: int) -> None:
        port = self._require_port()
        writer = {1: self._packet.write1ByteTxRx, 2: self._packet.write2ByteTxRx, 4: self._packet.write4ByteTxRx}[size]
        result, error = self._guarded(what, motor_id, lambda: writer(port, motor_id, address, value & 0xFFFFFFFF))
        self._check(what, motor_id, result, error)

    def _read(self, what: str, motor_id: int, address: int, size: int) -> int:
        port = self._require_port()
        reader = {1: self._packet.read1ByteTxRx, 2: self._packet.read2ByteTxRx, 4: self._packet.read4ByteTxRx}[size]
        value, result, error = self._guarded(what, motor_id, lambda: reader(port, motor_id, address))
        self._check(what, motor_id, result, error)
        return value

    # -- MotorBus -------------------------------------------------------------------------------
    def ping(self, motor_id: int) -> int:
        port = self._require_port()
        model, result, error = self._guarded("ping", motor_id, lambda: self._packet.ping(port, motor_id))
        self._check("ping", motor_id, result, error)
        return model

    def set_torque(self, motor_id: int, enabled: bool) -> None:
        self._write(f"torque {'on' if enabled else 'off'}", motor_id, ADDR_TORQUE_ENABLE, 1, int(enabled))

    def set_operating_mode(self, motor_id: int, mode: int) -> None:
        self._write(f"set operating mode {mode}", motor_id, ADDR_OPERATING_MODE, 1, mode)

    def set_profile(self, motor_id: int, velocity_units: int, acceleration_units: int) -> None:
        # Profile Acceleration (108) and Profile Velocity (112) are adjacent: one 8-byte write
        port = self._require_port()
        data = list(int(acceleration_units).to_bytes(4, "little")) + list(int(velocity_units).to_bytes(4, "little"))
        what = f"set profile velocity {velocity_units}, acceleration {acceleration_units}"
        result, error = self._guarded(what, motor_id, lambda: self._packet.writeTxRx(
            port, motor_id, ADDR_PROFILE_ACCELERATION, 8, data))
        self._check(what, motor_id, result, error)

    def write_goal(self, motor_id: int, ticks: int) -> None:
        self._write(f"write goal position {ticks}", motor_id, ADDR_GOAL_POSITION, 4, ticks)

    def sync_write_goals(self, goals: Mapping[int, int]) -> None:
        port = self._require_port()
        group = sdk.GroupSyncWrite(port, self._packet, ADDR_GOAL_POSITION, 4)
        for motor_id, ticks in goals.items():
            if not group.addParam(motor_id, list(int(ticks & 0xFFFFFFFF).to_bytes(4, "little"))):
                raise BusError(f"sync write goal: cannot add goal {ticks}", motor_id, self.port_name)
        result = self._guarded("sync write goals", None, group.txPacket)
        self._check(f"sync write goals to {', '.join(map(str, goals))}", None, result)

    def _sync_read(self, what: str, motor_ids: Sequence[int], start: int, length: int) -> sdk.GroupSyncRead:
        port = self._require_port()
        group = sdk.GroupSyncRead(port, self._packet, start, length)
        for motor_id in motor_ids:
            group.addParam(motor_id)
        result = self._guarded(what, None, group.txRxPacket)
        if result != sdk.COMM_SUCCESS:
            # the SDK stops at the first motor that did not answer; its data list stays empty
            missing = next((i for i in motor_ids if not group.data_dict.get(i)), None)
            self._check(what, missing, result)
        for motor_id in motor_ids:
            if not group.isAvailable(motor_id, start, length):
                raise BusError(f"{what}: no data", motor_id, self.port_name)
        return group

    def sync_read_states(self, motor_ids: Sequence[int]) -> dict[int, MotorState]:
        group = self._sync_read("sync read present position and velocity", motor_ids, _STATE_START, _STATE_LENGTH)
        return {i: MotorState(position_ticks=to_signed32(group.getData(i, ADDR_PRESENT_POSITION, 4)),
                              velocity_units=to_signed32(group.getData(i, ADDR_PRESENT_VELOCITY, 4)))
                for i in motor_ids}

    def read_hardware_error(self, motor_id: int) -> int:
        return self._read("read hardware error status", motor_id, ADDR_HARDWARE_ERROR_STATUS, 1)

    def sync_read_hardware_errors(self, motor_ids: Sequence[int]) -> dict[int, int]:
        group = self._sync_read("sync read hardware error status", motor_ids, ADDR_HARDWARE_ERROR_STATUS, 1)
        return {i: group.getData(i, ADDR_HARDWARE_ERROR_STATUS, 1) for i in motor_ids}

    def read_moving(self, motor_id: int) -> bool:
        return bool(self._read("read moving", motor_id, ADDR_MOVING, 1))

    def reboot(self, motor_id: int) -> None:
        port = self._require_port()
        result, error = self._guarded("reboot", motor_id, lambda: self._packet.reboot(port, motor_id))
        self._check("reboot", motor_id, result, error)
