"""Reading a cosim run log (MCAP) in Python: every topic decoded, the packed
exchange topics unpacked to the SolidKinematics and FluidLoads the solvers
sent, bit for bit (the format: PackedArrays in proto/cosim.proto).

    pip install mcap mcap-protobuf-support lz4 zstandard
    from cosim_log import exchanges
    for t, kinematics, loads, t_end in exchanges("runs/plate/hydrostatic_elastic_plate.mcap"):
        print(t, max(loads.pressure))

A log cut off by a killed run is read up to its last complete record (the
stock reader, `NonSeekingReader` with log_time_order=False); `exchanges`
then stops there with a note on stderr.
"""
import math
import struct
import sys

from google.protobuf import descriptor_pool, descriptor_pb2, message_factory
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader
from mcap_protobuf.decoder import DecoderFactory

MASK = (1 << 64) - 1


def _varint(value):
    out = bytearray()
    while True:
        b = value & 0x7F
        value >>= 7
        if value:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _f(bits):
    return struct.unpack("<d", struct.pack("<Q", bits))[0]


def _bits(value):
    return struct.unpack("<Q", struct.pack("<d", value))[0]


def _varints(payload):
    out, v, shift = [], 0, 0
    for b in payload:
        v |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            out.append(v)
            v, shift = 0, 0
    return out


# SolidKinematics: (position, velocity) field pairs for predictor 3, and
# (x, y, interface_index, normal_x, normal_y, segment_length) for predictor 4.
KINEMATICS = {"motion": {1: 3, 2: 4}, "chord": (1, 2, 8, 9, 10, 11)}
LOADS = {"motion": {}, "chord": None}


def _chord(number, n, this, chord):
    fx, fy, fi, nx, ny, ds = chord
    x, y, idx = this.get(fx), this.get(fy), this.get(fi)
    if x is None or y is None or idx is None or len(idx) != n or len(x) != len(y) or any(i >= len(x) for i in idx):
        return None
    at = lambda j: (_f(x[idx[j]]), _f(y[idx[j]]))
    norm = lambda dx, dy: math.sqrt(dx * dx + dy * dy)
    out = []
    for j in range(n):
        c = at(j)
        p = at(j - 1) if j > 0 else None
        q = at(j + 1) if j + 1 < n else None
        if p is not None and q is None:
            q = (c[0] + (c[0] - p[0]), c[1] + (c[1] - p[1]))
        elif p is None and q is not None:
            p = (c[0] - (q[0] - c[0]), c[1] - (q[1] - c[1]))
        elif p is None:
            p = q = c
        tx, ty = q[0] - p[0], q[1] - p[1]
        length = norm(tx, ty)
        if number == ds:
            v = 0.5 * norm(c[0] - p[0], c[1] - p[1]) + 0.5 * norm(q[0] - c[0], q[1] - c[1])
        elif not length > 0.0:
            v = 0.0
        elif number == nx:
            v = ty / length
        else:
            v = -tx / length
        out.append(_bits(v))
    return out


class Unpacker:
    """One exchange topic's history (the last two values of each field)."""

    def __init__(self, layout):
        self.layout = layout
        self.history = {}

    def _predictions(self, f, n, dt, this):
        p1, p2 = self.history.get(f.number, (None, None))
        p1 = p1 if p1 is not None and len(p1) == n else None
        p2 = p2 if p2 is not None and len(p2) == n else None
        if f.predictor == 0:
            return [0] * n
        if f.predictor == 1 and p1 is not None:
            return p1
        if f.predictor == 2 and p1 is not None and p2 is not None:
            return [(2 * a - b) & MASK for a, b in zip(p1, p2)]
        if f.predictor == 3 and p1 is not None and f.number in self.layout["motion"]:
            vel = self.layout["motion"][f.number]
            v1 = self.history.get(vel, (None, None))[0]
            v = this.get(vel)
            if v1 is not None and v is not None and len(v1) == n and len(v) == n:
                return [_bits(_f(p1[k]) + (dt * 0.5) * (_f(v[k]) + _f(v1[k]))) for k in range(n)]
        if f.predictor == 4 and self.layout["chord"]:
            pred = _chord(f.number, n, this, self.layout["chord"])
            if pred is not None:
                return pred
        raise ValueError(f"field {f.number}: predictor {f.predictor} needs data the log does not have")

    def unpack(self, packed):
        """The bytes of the message a cosim.v1.PackedArrays stands for."""
        if not packed.fields:
            return bytes(packed.raw)
        this = {}
        for stage in (0, 1, 2):
            for f in packed.fields:
                if {3: 1, 4: 2}.get(f.predictor, 0) != stage:
                    continue
                if f.width == 1:
                    this[f.number] = _varints(f.planes)
                    continue
                n = len(f.planes) // 8
                pred = self._predictions(f, n, packed.dt, this)
                values = []
                for k in range(n):
                    z = int.from_bytes(bytes(f.planes[b * n + k] for b in range(8)), "little")
                    d = (z >> 1) ^ (-(z & 1) & MASK)
                    values.append((d + pred[k]) & MASK)
                this[f.number] = values
        out = bytearray()
        for f in packed.fields:
            out += _varint(f.number << 3 | 2) + _varint(len(f.planes))
            if f.width == 1:
                out += f.planes
            else:
                out += b"".join(struct.pack("<Q", v) for v in this[f.number])
        for f in packed.fields:
            if f.width == 8:
                self.history[f.number] = (this[f.number], self.history.get(f.number, (None, None))[0])
        return bytes(out)


def _classes(schema_data):
    fds = descriptor_pb2.FileDescriptorSet.FromString(schema_data)
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    get = lambda name: message_factory.GetMessageClass(pool.FindMessageTypeByName(name))
    return get("cosim.v1.SolidKinematics"), get("cosim.v1.FluidLoads")


def messages(path, topics=None):
    """(topic, log time in s, decoded message) of every message, in file order."""
    with open(path, "rb") as f:
        reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()])
        try:
            for schema, channel, message, decoded in reader.iter_decoded_messages(topics=topics, log_time_order=False):
                yield channel.topic, message.log_time * 1e-9, decoded, schema
        except (McapError, EOFError) as e:
            print(f"{path}: cut off here ({type(e).__name__}: {e})", file=sys.stderr)


def exchanges(path):
    """(t, SolidKinematics, FluidLoads, t + dt) of every logged step: the
    coupling particles at the step's start and the loads the fluid answered
    at its end."""
    unpack = {"/solid_to_fluid/kinematics": Unpacker(KINEMATICS), "/fluid_to_solid/loads": Unpacker(LOADS)}
    classes, kin = None, None
    for topic, t, msg, schema in messages(path, topics=list(unpack)):
        if classes is None:
            classes = _classes(schema.data)
        raw = unpack[topic].unpack(msg)
        if topic == "/solid_to_fluid/kinematics":
            kin = (t, classes[0].FromString(raw))
        elif kin is not None:
            yield kin[0], kin[1], classes[1].FromString(raw), t
