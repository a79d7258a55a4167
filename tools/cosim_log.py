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


class Unpacker:
    """One exchange topic's history (the last two values of each field)."""

    def __init__(self):
        self.history = {}

    def unpack(self, packed):
        """The bytes of the message a cosim.v1.PackedArrays stands for."""
        if not packed.fields:
            return bytes(packed.raw)
        out = bytearray()
        for f in packed.fields:
            out += _varint(f.number << 3 | 2) + _varint(len(f.planes))
            if f.width == 1:
                out += f.planes
                continue
            n = len(f.planes) // 8
            p1, p2 = self.history.get(f.number, (None, None))
            values = []
            for k in range(n):
                z = int.from_bytes(bytes(f.planes[b * n + k] for b in range(8)), "little")
                d = (z >> 1) ^ (-(z & 1) & MASK)
                pred = {0: 0, 1: p1[k] if p1 else 0, 2: (2 * p1[k] - p2[k]) if p1 and p2 else 0}[f.predictor]
                values.append((d + pred) & MASK)
            out += b"".join(struct.pack("<Q", v) for v in values)
            self.history[f.number] = (values, p1)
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
    unpack = {"/solid_to_fluid/kinematics": Unpacker(), "/fluid_to_solid/loads": Unpacker()}
    classes, kin = None, None
    for topic, t, msg, schema in messages(path, topics=list(unpack)):
        if classes is None:
            classes = _classes(schema.data)
        raw = unpack[topic].unpack(msg)
        if topic == "/solid_to_fluid/kinematics":
            kin = (t, classes[0].FromString(raw))
        elif kin is not None:
            yield kin[0], kin[1], classes[1].FromString(raw), t
